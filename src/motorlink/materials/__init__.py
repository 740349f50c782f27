"""motorlink.materials"""
