"""Vehicle facts that several nodes' parameter declarations share (one value each).

The plant and the inner controller must use the same actuator limit, and the observers and
the inner controller the same nominal inertia J0 of the control-oriented model (eq. 3); each
node declares its own parameter, with its default taken from here, and a run refuses a
parameter file in which the plant's and the controller's torque limits disagree.
"""
# Diagonal of J0 [kg m^2] (x roll, y yaw, z pitch), Sec. V of the paper.
INERTIA_J0 = (56241.0, 1.0e6, 985392.0)
# Per-axis actuator torque limit [N m] (docs/scenarios.md: the limit sweep).
TORQUE_LIMIT_NM = (4.0e5, 4.0e5, 4.0e5)
# Flight-software step [s] (100 Hz, Sec. V).
DT_S = 0.01
