"""ultra_lite.experiments"""
