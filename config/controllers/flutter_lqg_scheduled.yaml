controller_file: config/controllers/flutter_lqg_scheduled.npz
design_airspeed_mps:
- 30.0
- 34.0
- 36.0
- 38.0
- 40.0
dt_s: 0.001
schedule: interpolated
states: 47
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
- tip_deflection: 1.0
  tip_twist: 100.0
  command: 1.0
  root_bending_moment: 0.0
  state_regularisation: 1.0e-08
  process_command: 0.01
  process_modal: 1.0
  measurement:
  - 10000.0
  - 1.0e-06
  - 1.0e-06
  - 1.0
- tip_deflection: 1.0
  tip_twist: 100.0
  command: 1.0
  root_bending_moment: 0.0
  state_regularisation: 1.0e-08
  process_command: 0.01
  process_modal: 1.0
  measurement:
  - 10000.0
  - 1.0e-06
  - 1.0e-06
  - 1.0
- tip_deflection: 1.0
  tip_twist: 100.0
  command: 1.0
  root_bending_moment: 0.0
  state_regularisation: 1.0e-08
  process_command: 0.01
  process_modal: 1.0
  measurement:
  - 10000.0
  - 1.0e-06
  - 1.0e-06
  - 1.0
- tip_deflection: 1.0
  tip_twist: 100.0
  command: 1.0
  root_bending_moment: 0.0
  state_regularisation: 1.0e-08
  process_command: 0.01
  process_modal: 1.0
  measurement:
  - 10000.0
  - 1.0e-06
  - 1.0e-06
  - 1.0
- tip_deflection: 1.0
  tip_twist: 100.0
  command: 1.0
  root_bending_moment: 0.0
  state_regularisation: 1.0e-08
  process_command: 0.01
  process_modal: 1.0
  measurement:
  - 10000.0
  - 1.0e-06
  - 1.0e-06
  - 1.0
designs:
- method: LQG (dlqr + dlqe, current estimator)
  plant_states: 47
  regulator_spectral_radius: 0.9987095616019155
  estimator_spectral_radius: 0.9997467914303647
  wing: hale
  aero_model: wagner
  modes:
  - 5
  - 5
  turbulence: null
  controller_spectral_radius: 0.9997353718046009
  objective: flutter
- method: LQG (dlqr + dlqe, current estimator)
  plant_states: 47
  regulator_spectral_radius: 0.9987979889157128
  estimator_spectral_radius: 0.9998353761695447
  wing: hale
  aero_model: wagner
  modes:
  - 5
  - 5
  turbulence: null
  controller_spectral_radius: 0.9998280854419647
  objective: flutter
- method: LQG (dlqr + dlqe, current estimator)
  plant_states: 47
  regulator_spectral_radius: 0.9986528734713598
  estimator_spectral_radius: 0.9998861720165061
  wing: hale
  aero_model: wagner
  modes:
  - 5
  - 5
  turbulence: null
  controller_spectral_radius: 0.9998778173552311
  objective: flutter
- method: LQG (dlqr + dlqe, current estimator)
  plant_states: 47
  regulator_spectral_radius: 0.9991065518543973
  estimator_spectral_radius: 0.9999301602179689
  wing: hale
  aero_model: wagner
  modes:
  - 5
  - 5
  turbulence: null
  controller_spectral_radius: 0.9999175510044759
  objective: flutter
- method: LQG (dlqr + dlqe, current estimator)
  plant_states: 47
  regulator_spectral_radius: 0.999593419194892
  estimator_spectral_radius: 0.9999653205906347
  wing: hale
  aero_model: wagner
  modes:
  - 5
  - 5
  turbulence: null
  controller_spectral_radius: 0.9999396363160713
  objective: flutter
