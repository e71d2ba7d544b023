"""Finite-time multivariable super-twisting controllers (eqs. 21-24, 39-41), the compared law, the
gain checker, and their nodes.
"""
