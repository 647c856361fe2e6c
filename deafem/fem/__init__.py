"""deafem.fem"""
