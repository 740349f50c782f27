"""motorlink.perturbation"""
