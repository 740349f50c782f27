"""motorlink.reports"""
