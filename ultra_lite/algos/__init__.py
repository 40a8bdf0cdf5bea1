"""ultra_lite.algos"""
