# The paper's values: Table 3 controller gains, the Sec. V SISO observer gains on both loops
# (the paper gives no SESO gains for the 6-DOF run), J0 of Sec. V. Expected to FAIL the
# checker: gamma = 1.5 violates 0 < gamma < 1 of (21)/(39), among others.
/**:
  ros__parameters:
    dt: 0.01            # s
outer_controller:
  ros__parameters:
    law: proposed
    k: 2.0
    k1: 2.0
    k2: 4.0
    k3: 1.0
    k4: 0.5
    gamma: 1.5
    epsilon: 0.01       # rad
inner_controller:
  ros__parameters:
    law: proposed
    k: 15.0
    k1: 5.0
    k2: 4.5
    k3: 0.2
    k4: 0.2
    gamma: 1.5
    epsilon: 0.01       # rad/s
    inertia: [56241.0, 1000000.0, 985392.0]      # kg m^2
    torque_limit: [400000.0, 400000.0, 400000.0]  # N m
    use_rate_command_derivative: true
    anti_windup: true
outer_observer:
  ros__parameters:
    seso: {beta_1: 4.0, beta_2: 18.0, a: 2.0, b: 18.0}
    steso: {beta_1: 5.0, beta_2: 20.0, beta_3: 1.5, beta_4: 150.0, a: 0.5}
inner_observer:
  ros__parameters:
    seso: {beta_1: 4.0, beta_2: 18.0, a: 2.0, b: 18.0}
    steso: {beta_1: 5.0, beta_2: 20.0, beta_3: 1.5, beta_4: 150.0, a: 0.5}
