"""Scenarios, the in-process reference closed loop, the node-graph launcher, summaries, plots and
benchmarks.
"""
