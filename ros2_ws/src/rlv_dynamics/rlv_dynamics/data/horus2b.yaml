# Vehicle file of the RLV truth model (rlv_dynamics). Replace it with your own vehicle:
# same keys, SI units, radians where not stated otherwise. See docs/plant.md.
name: HORUS-2B
source: >-
  E. Mooij, "The HORUS-2B reference vehicle", TU Delft 1995 (clean aerodynamic tables as
  tabulated in david-bermejo/gnc-reentry-simulator); J0 from Mu et al., IEEE Access 2019.
mass: 26029.0                            # kg
reference_area: 110.0                    # m^2 (S)
lateral_reference_length: 13.0           # m (b: roll and yaw moments, roll/yaw rates)
longitudinal_reference_length: 23.0      # m (c: pitching moment, pitch rate)
inertia: [56241.0, 1000000.0, 985392.0] # kg m^2, J0 = diag(Jx roll, Jy yaw, Jz pitch), paper
aero_table: horus2b_clean_aero.csv       # long format (coefficient, alpha_deg, mach, value);
                                         # a relative path is relative to this file
# Columns of the table the plant needs. *_beta are per DEGREE of sideslip (table README).
# Axes of the table: x forward, y right, z down (conventional); mapped in docs/plant.md sec. 5.
coefficients:
  lift: CL
  drag: CD
  pitch_moment: Cm
  side_force_beta: CY_beta
  roll_moment_beta: Cl_beta
  yaw_moment_beta: Cn_beta
beta_unit: deg
# Damping derivatives (not in the HORUS data): Space Shuttle / winged-cone magnitudes, per rad
# of the non-dimensional rate omega*L/(2V), conventional axes (p roll, q pitch, r yaw nose-right).
damping:
  Clp: -0.23       # roll moment per p b/(2V)
  Clr: 0.065       # roll moment per r b/(2V)
  Cnp: 0.01        # yaw moment per p b/(2V)
  Cnr: -0.4        # yaw moment per r b/(2V)
  Cmq: -0.4        # pitch moment per q c/(2V)
# The clean Cm is untrimmed. The body flap is assumed to trim the vehicle on this angle-of-
# attack schedule: the plant applies Cm(alpha, M) - (1 - untrimmed_fraction) Cm(alpha_trim(M), M).
# untrimmed_fraction is the part of the trim moment the flap schedule misses (a disturbance).
pitch_trim:
  mode: schedule          # schedule | untrimmed (full clean Cm) | none (no static Cm)
  untrimmed_fraction: 0.1
  mach: [3.0, 6.0, 10.0, 20.0]
  alpha_deg: [20.0, 30.0, 45.0, 51.2452]
