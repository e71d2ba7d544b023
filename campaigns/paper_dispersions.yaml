# Monte Carlo dispersions of the re-entry attitude-control reproduction (Mu et al. 2019):
# model uncertainty of the truth model (the controllers and observers keep the nominal J0 and
# aerodynamics), the atmosphere, the initial attitude and rates, the disturbance torque and
# the actuator authority. Every scenario flies run i with the same draws (paired).
# Run: scripts/run_campaign.sh campaigns/paper_dispersions.yaml --runs 1000
# Keys, distributions and apply modes: docs/campaigns.md.
base: paper                        # ros2_ws/src/rlv_bringup/config/paper.yaml
scenarios: [proposed, steso, compared]
runs: 1000                         # per scenario
seed: 2019
duration: 500.0                    # s, the paper's re-entry
retain_worst: 5                    # full time series of the 5 worst runs per scenario
worst_metric: max_abs_attitude_error_after_convergence_deg.gamma
envelope_step: 1.0                 # s
dispersions:
  # Plant inertia per axis (J = J0 * scale; the COM of the controllers keeps J0).
  - {key: 'rlv_plant.uncertainty.inertia_scale[0]', distribution: normal, mean: 1.0, sigma: 0.1}
  - {key: 'rlv_plant.uncertainty.inertia_scale[1]', distribution: normal, mean: 1.0, sigma: 0.1}
  - {key: 'rlv_plant.uncertainty.inertia_scale[2]', distribution: normal, mean: 1.0, sigma: 0.1}
  # Aerodynamic coefficient scales.
  - {key: rlv_plant.uncertainty.cl_scale, distribution: normal, mean: 1.0, sigma: 0.05}
  - {key: rlv_plant.uncertainty.cd_scale, distribution: normal, mean: 1.0, sigma: 0.05}
  - {key: rlv_plant.uncertainty.pitch_moment_scale, distribution: normal, mean: 1.0, sigma: 0.1}
  - {key: rlv_plant.uncertainty.damping_scale, distribution: uniform, bounds: [0.7, 1.3]}
  # Atmospheric density (rho = rho_US76 * scale).
  - {key: rlv_plant.atmosphere.density_scale, distribution: normal, mean: 1.0, sigma: 0.05}
  # Initial attitude errors [deg] added to the paper's initial (alpha, beta, roll).
  - {key: 'rlv_plant.initial.attitude_deg[0]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.attitude_deg[1]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.attitude_deg[2]', distribution: normal, mean: 0.0, sigma: 1.0, apply: add}
  # Initial body-rate errors [deg/s].
  - {key: 'rlv_plant.initial.angular_velocity_deg_s[0]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.angular_velocity_deg_s[1]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  - {key: 'rlv_plant.initial.angular_velocity_deg_s[2]', distribution: normal, mean: 0.0, sigma: 0.5, apply: add}
  # Disturbance torque: amplitude (scale of the paper's per-axis amplitudes), frequency, phase.
  - {key: rlv_plant.disturbance.amplitude, distribution: uniform, bounds: [0.5, 2.0], apply: scale}
  - {key: rlv_plant.disturbance.angular_frequency, distribution: uniform, bounds: [0.5, 2.0], apply: scale}
  - {key: 'rlv_plant.disturbance.phase[0]', distribution: uniform, bounds: [0.0, 6.283185307179586]}
  - {key: 'rlv_plant.disturbance.phase[1]', distribution: uniform, bounds: [0.0, 6.283185307179586]}
  - {key: 'rlv_plant.disturbance.phase[2]', distribution: uniform, bounds: [0.0, 6.283185307179586]}
  # Actuator limit (plant and inner controller together; outer acceleration limit follows).
  - {key: actuator.torque_limit_scale, distribution: list, values: [0.8, 0.9, 1.0, 1.1]}
