"""Truth model of the RLV in re-entry: 6-DOF rigid body, US76 atmosphere, HORUS-2B aerodynamics,
and the plant simulator node.
"""
