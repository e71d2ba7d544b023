# A hand-made set that satisfies every condition the gain checker lists (Table 1 with
# eq. (10) consistency, eq. (32), P, Q > 0 of (31), Xi > 0 of (34), 0 < gamma < 1), for the
# bounds given in the gain_check block.
/**:
  ros__parameters:
    dt: 0.01            # s
gain_check:
  ros__parameters:
    varpi_1: 0.1        # bound of ||d Delta_f / dt||
    varpi_2: 0.1
    delta_1: 0.1        # Theorem 2: ||v|| <= delta ||s||
    delta_2: 0.1
    observer: both
outer_controller:
  ros__parameters:
    law: proposed
    k: 2.0
    k1: 2.0
    k2: 4.0
    k3: 10.0
    k4: 59.0
    gamma: 0.5
    epsilon: 0.01
inner_controller:
  ros__parameters:
    law: proposed
    k: 15.0
    k1: 2.0
    k2: 4.0
    k3: 10.0
    k4: 59.0
    gamma: 0.5
    epsilon: 0.01
    inertia: [56241.0, 1000000.0, 985392.0]
    torque_limit: [.inf, .inf, .inf]
outer_observer:
  ros__parameters:
    seso: {beta_1: 2.0, beta_2: 10.0, a: 4.0, b: 10.0}   # eps(10) = (16-4-4)/8 = 1
    steso: {beta_1: 5.0, beta_2: 20.0, beta_3: 1.5, beta_4: 150.0, a: 0.5}
inner_observer:
  ros__parameters:
    seso: {beta_1: 2.0, beta_2: 10.0, a: 4.0, b: 10.0}
    steso: {beta_1: 5.0, beta_2: 20.0, beta_3: 1.5, beta_4: 150.0, a: 0.5}
