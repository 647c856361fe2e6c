"""deafem.mesh"""
