"""ultra_lite.envs"""
