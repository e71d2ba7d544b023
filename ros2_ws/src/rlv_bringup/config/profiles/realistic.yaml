# Profile "realistic": an overlay on top of the base parameter file (paper.yaml by default):
# sensors, actuator dynamics and a plant that differs from the model the observers and
# controllers assume (they keep J0 and the nominal aerodynamics). Only the keys it changes.
# SI units and radians; each value's source or reasoning is in docs/realism.md.
rlv_plant:
  ros__parameters:
    sensors:
      enabled: true
      seed: 0                          # campaigns set one per run index
      noise_scale: 1.0
      gyro:
        noise_density: 1.4544e-5       # rad/s/sqrt(Hz) = 0.05 deg/sqrt(h) ARW (tactical FOG)
        bias_sigma: 4.8481e-6          # rad/s = 1 deg/h turn-on bias (1 sigma)
        bias_random_walk: 4.0400e-8    # rad/s/sqrt(s) = 0.5 deg/h/sqrt(h) rate random walk
        quantization: 4.8481e-5        # rad/s = 0.1 arcsec angle quantum per 0.01 s sample
      navigation:
        attitude_noise: 1.7453e-4      # rad = 0.01 deg white (alpha, beta, roll)
        attitude_bias_sigma: 8.7266e-4 # rad = 0.05 deg Gauss-Markov (stationary sigma)
        correlation_time: 100.0        # s
    actuator:
      time_constant: 0.03              # s, first-order lag (about 5 Hz bandwidth)
      rate_limit: 1.0e+7               # N m/s per axis (0 to the 4e5 N m limit in 40 ms)
    uncertainty:
      inertia_scale: [1.1, 1.1, 1.1]   # J = 1.1 J0 (the COM keeps J0)
      cl_scale: 0.95
      cd_scale: 1.05
      pitch_moment_scale: 1.1
      damping_scale: 0.9
    atmosphere:
      density_scale: 1.05
