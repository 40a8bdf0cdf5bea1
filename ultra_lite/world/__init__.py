"""ultra_lite.world"""
