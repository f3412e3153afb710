"""Small shared modules at the bottom of the house: the error types, the machine's settings, the
JSON policy and the description of a machine.
"""
