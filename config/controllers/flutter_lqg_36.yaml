controller_file: config/controllers/flutter_lqg_36.npz
design_airspeed_mps: 36.0
dt_s: 0.001
schedule: dynamic_pressure
states: 45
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
  tip_deflection: 1.0
  tip_twist: 100.0
  command: 1.0
  state_regularisation: 1.0e-08
  process_command: 0.01
  process_modal: 1.0
  measurement:
  - 10000.0
  - 1.0e-06
  - 1.0e-06
  - 1.0
method: LQG (dlqr + dlqe, current estimator)
plant_states: 45
regulator_spectral_radius: 0.998652873471363
estimator_spectral_radius: 0.9998861720164983
wing: hale
aero_model: wagner
modes:
- 5
- 5
controller_spectral_radius: 0.9998778173552221
