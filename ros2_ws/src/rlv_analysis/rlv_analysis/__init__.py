"""Experiments above the flight stack: reports, comparisons, checks, bag plots and time series."""
