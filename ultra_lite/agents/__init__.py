"""ultra_lite.agents"""
