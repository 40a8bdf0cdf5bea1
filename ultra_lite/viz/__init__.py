"""ultra_lite.viz"""
