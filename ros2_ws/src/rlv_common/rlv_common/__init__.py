"""Shared pieces of the rlv-gnc stack: the control-oriented model (eq. 3), parameter files, topic
names, QoS and message conversions.
"""
