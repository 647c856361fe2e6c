"""deafem.coupled"""
