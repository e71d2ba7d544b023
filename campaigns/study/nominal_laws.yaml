# Study campaign: the law variants beside the proposed scheme on the nominal dispersions
# (deadbeat-branch fraction, tracking, torque; claim 5 against the explicit and linear laws).
# 1000 runs x 10 schemes x 30 s: the variants differ in the initial transient (P99 of the
# outer convergence on the nominal campaign: 14.4 s, plus the 5 s hold).
base: paper                        # ros2_ws/src/rlv_bringup/config/paper.yaml
seed: 2019
retain_worst: 2                    # full time series of the 2 worst runs per scheme
worst_metric: max_abs_attitude_error_after_convergence_deg.gamma
envelope_step: 1.0                 # s
scenarios:
  - proposed
  # Law variants of the proposed scheme (docs/controllers.md): the classical baseline, the
  # paper-literal explicit law, the implicit law with h = dt, the explicit law with a smooth
  # rate-command derivative, and the outer shaping variants.
  - linear                         # SESO + the classical baseline law (docs/controllers.md)
  - {name: explicit, from: proposed, set: {outer_controller.discretization: explicit, inner_controller.discretization: explicit}}
  - {name: implicit_h1, from: proposed, set: {outer_controller.implicit_horizon: 1.0}}
  - name: explicit_levant
    from: proposed
    set: {outer_controller.discretization: explicit, inner_controller.discretization: explicit, outer_controller.rate_command_derivative: levant}
  - name: explicit_command_filter
    from: proposed
    set: {outer_controller.discretization: explicit, inner_controller.discretization: explicit, outer_controller.rate_command_derivative: command_filter}
  - {name: acceleration_limit, from: proposed, set: {outer_controller.shaping: acceleration_limit}}
  # Shorter outer implicit horizons than the shipped 50 dt: a higher deadbeat gain 1/h on the
  # measured attitude (h = 4 dt: 25 /s, the shortest stable one; h = 25 dt: 4 /s).
  - {name: outer_h4, from: proposed, set: {outer_controller.implicit_horizon: 4.0}}
  - {name: outer_h25, from: proposed, set: {outer_controller.implicit_horizon: 25.0}}
  - {name: no_acceleration_limit, from: proposed, set: {outer_controller.shaping: none}}
runs: 1000                         # per scheme
duration: 30.0                     # s
dispersions:
  # Plant inertia per axis (J = J0 * scale; the controllers and observers keep J0). The
  # uncertainty and density draws scale the base value (1 in paper.yaml, a profile's value).
  - {key: 'rlv_plant.uncertainty.inertia_scale[0]', distribution: normal, mean: 1.0, sigma: 0.1, apply: scale}
  - {key: 'rlv_plant.uncertainty.inertia_scale[1]', distribution: normal, mean: 1.0, sigma: 0.1, apply: scale}
  - {key: 'rlv_plant.uncertainty.inertia_scale[2]', distribution: normal, mean: 1.0, sigma: 0.1, apply: scale}
  # Aerodynamic coefficient scales, damping, density.
  - {key: rlv_plant.uncertainty.cl_scale, distribution: normal, mean: 1.0, sigma: 0.05, apply: scale}
  - {key: rlv_plant.uncertainty.cd_scale, distribution: normal, mean: 1.0, sigma: 0.05, apply: scale}
  - {key: rlv_plant.uncertainty.pitch_moment_scale, distribution: normal, mean: 1.0, sigma: 0.1, apply: scale}
  - {key: rlv_plant.uncertainty.damping_scale, distribution: uniform, bounds: [0.7, 1.3], apply: scale}
  - {key: rlv_plant.atmosphere.density_scale, distribution: normal, mean: 1.0, sigma: 0.05, apply: scale}
  # Initial attitude [deg] and body-rate [deg/s] errors.
  - {key: 'rlv_plant.initial.attitude_deg[0]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.attitude_deg[1]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.attitude_deg[2]', distribution: normal, mean: 0.0, sigma: 1.0, apply: add}
  - {key: 'rlv_plant.initial.angular_velocity_deg_s[0]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.angular_velocity_deg_s[1]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.angular_velocity_deg_s[2]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  # Disturbance amplitude (scale of the paper's per-axis amplitudes).
  - {key: rlv_plant.disturbance.amplitude, distribution: uniform, bounds: [0.5, 2.0], apply: scale}
  # Disturbance frequency and phases.
  - {key: rlv_plant.disturbance.angular_frequency, distribution: uniform, bounds: [0.5, 2.0], apply: scale}
  - {key: 'rlv_plant.disturbance.phase[0]', distribution: uniform, bounds: [0.0, 6.283185307179586]}
  - {key: 'rlv_plant.disturbance.phase[1]', distribution: uniform, bounds: [0.0, 6.283185307179586]}
  - {key: 'rlv_plant.disturbance.phase[2]', distribution: uniform, bounds: [0.0, 6.283185307179586]}
  # Actuator limit (plant and inner controller together; outer acceleration limit follows).
  - {key: actuator.torque_limit_scale, distribution: list, values: [0.8, 0.9, 1.0, 1.1]}
