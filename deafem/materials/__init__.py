"""deafem.materials"""
