"""deafem.measure"""
