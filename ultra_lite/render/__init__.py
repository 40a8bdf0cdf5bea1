"""ultra_lite.render"""
