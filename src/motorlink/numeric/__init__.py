"""motorlink.numeric"""
