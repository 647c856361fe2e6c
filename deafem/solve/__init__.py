"""deafem.solve"""
