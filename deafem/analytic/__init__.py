"""deafem.analytic"""
