"""SESO and STESO extended state observers (Mu et al. 2019, eqs. 5, 15, 42) and their nodes."""
