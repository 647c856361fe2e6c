"""deafem.sweep"""
