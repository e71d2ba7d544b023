"""Attitude-command (guidance) profile for the RLV re-entry and its publisher node."""
