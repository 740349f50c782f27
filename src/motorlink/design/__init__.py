"""motorlink.design"""
