"""motorlink.model"""
