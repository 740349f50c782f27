"""motorlink.symbolic"""
