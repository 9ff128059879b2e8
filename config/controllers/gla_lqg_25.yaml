controller_file: config/controllers/gla_lqg_25.npz
design_airspeed_mps: 25.0
dt_s: 0.001
schedule: dynamic_pressure
states: 49
inputs:
- tip_acceleration_z_mps2
- tip_angular_rate_x_rad_s
- tip_angular_rate_y_rad_s
- root_bending_moment_nm
outputs:
- flap_1_command_rad
command_limit_rad:
- 0.35
weights:
  tip_deflection: 0.0
  tip_twist: 0.0
  command: 1.0
  root_bending_moment: 2.0e-08
  state_regularisation: 1.0e-08
  process_command: 0.01
  process_modal: 1.0
  measurement:
  - 10000.0
  - 1.0e-06
  - 1.0e-06
  - 1.0
method: LQG (dlqr + dlqe, current estimator)
plant_states: 49
regulator_spectral_radius: 0.9999531319569837
estimator_spectral_radius: 0.9999768356574683
wing: hale
aero_model: wagner
modes:
- 5
- 5
turbulence:
  model: dryden
  sigma_mps: 1.0
  length_m: 533.4
  seed: 0
controller_spectral_radius: 0.9999823269733007
objective: gla
