# Defaults of the wing_sim node (ros__parameters format):
#   wing_sim_node --ros-args --params-file config/wing_sim.yaml
# docs/ros_interface.md describes every parameter, its range and whether it can change at runtime.
wing_sim:
  ros__parameters:
    # model (a change rebuilds the model and resets it to rest)
    wing: hale                      # preset in config/wings/ or a path to a wing YAML file
    aero_model: wagner              # wagner | peters2d
    bending_modes: 5                # P
    torsion_modes: 5                # Q
    nonlinear_stiffness: true
    nonlinear_inertia: true
    structural_damping: -1.0        # modal damping ratio; -1 = the wing file's value
    # stepping
    rate_hz: 1000                   # (integer) ticks per second of simulated time; each tick advances 1/rate_hz s
    real_time_factor: 1.0           # simulated s per wall s; 0 = as fast as possible
    max_catchup_ticks: 50           # ticks run at most per wake-up when behind schedule
    realtime_priority: 0            # SCHED_FIFO priority of the stepping thread, 1..99 (root); 0 = normal (start-up only)
    publish_clock: false            # publish /clock (simulated time)
    # inputs
    initial_airspeed: 0.0           # m/s, at start and after ~/reset
    airspeed_limits: [0.0, 80.0]    # m/s; commands outside are refused
    airspeed_slew_rate: 5.0         # m/s^2; 0 = airspeed commands apply at once
    kick_tip_velocity: 0.5          # m/s, tip-velocity impulse of ~/kick
    # gusts and turbulence (docs/gusts.md); ~/gust adds a held vertical velocity, ~/trigger_gust fires a 1-cos gust
    turbulence_model: "off"         # off | dryden | von_karman (vertical, frozen, seeded)
    turbulence_sigma_mps: 1.0       # rms vertical velocity, m/s
    turbulence_length_scale_m: 533.4  # L, m
    turbulence_seed: 0              # (integer) noise seed: the same seed, rate and airspeed give the same series
    gust_amplitude_mps: 1.0         # U_ds of the ~/trigger_gust 1-cos gust, m/s
    gust_gradient_m: 10.0           # its gradient H (half length), m
    lockstep: false                 # step tick k+1 only after the stamped command for tick k arrived (real_time_factor 0)
    lockstep_timeout_s: 1.0         # s of wall time a lockstep tick waits for its command before stepping anyway
    # sensors (~/tip_imu, ~/root_loads bending moment): white noise standard deviations, seeded
    sensor_noise_acceleration: 0.0  # m/s^2
    sensor_noise_angular_rate: 0.0  # rad/s
    sensor_noise_root_moment: 0.0   # N m
    sensor_noise_seed: 0
    # outputs
    state_decimation: 1             # publish the state topics every N-th tick
    shape_rate_hz: 20.0             # ~/wing_shape rate in simulated time, Hz; 0 = off
    shape_points: 33                # points of the ~/wing_shape LINE_STRIP
    diagnostics_rate_hz: 1.0        # /diagnostics rate in wall-clock time, Hz
    rerun: "off"                    # off | save:PATH | connect[:URL] | spawn | serve[:WEB[:GRPC]] (start-up only)
    rerun_exaggeration: 1.0         # 3D wing drawn this many times true scale (-), start-up only
    start_paused: false             # start with stepping paused; resume with ~/pause (data: false)
