"""Entity paths and timelines of wing_sim's rerun recordings (what `rerun_stream` logs, `blueprint` lays out).

Plain strings only, so that the layouts and the stream share them without importing each other.
"""

__all__ = [
    "SIM_TIME", "AIRSPEED_TIMELINE", "WING", "WING_AXIS", "WING_SURFACE", "WING_UNDEFORMED",
    "TIP_DEFLECTION", "TIP_TWIST", "MODES_BENDING", "MODES_TORSION", "MODES_ETA", "AIRSPEED", "FLAPS",
    "ROOT_SHEAR", "ROOT_BENDING", "ROOT_TORSION", "DIAGNOSTICS", "FLUTTER_DAMPING", "FLUTTER_FREQUENCY",
    "GUST", "GUST_VELOCITY", "GUST_TURBULENCE", "GUST_KUSSNER",
    "CONTROL_FLAP", "CONTROL_FLAP_COMMAND", "CONTROL_FLAP_ANGLE", "CONTROL_ENABLED", "SENSOR_TIP_ACCELERATION",
    "SENSOR_TIP_RATES", "SENSOR_ROOT_MOMENT",
]

SIM_TIME = "sim_time"
AIRSPEED_TIMELINE = "airspeed"
WING = "/wing"
WING_AXIS = "/wing/elastic_axis"
WING_SURFACE = "/wing/surface"
WING_UNDEFORMED = "/wing/undeformed"
TIP_DEFLECTION = "/tip/deflection_m"
TIP_TWIST = "/tip/twist_rad"
MODES_BENDING = "/modes/bending_m"
MODES_TORSION = "/modes/torsion_rad"
MODES_ETA = "/modes/eta"          # all of eta, when the bending/torsion split is not known
AIRSPEED = "/inputs/airspeed_mps"
FLAPS = "/inputs/flap_rad"
ROOT_SHEAR = "/loads/root_shear_n"
ROOT_BENDING = "/loads/root_bending_moment_nm"
ROOT_TORSION = "/loads/root_torsion_nm"
GUST = "/gust"
GUST_VELOCITY = "/gust/velocity_mps"        # the applied vertical gust velocity w_g (all parts)
GUST_TURBULENCE = "/gust/turbulence_mps"    # its turbulence part: the shaping filter's output
GUST_KUSSNER = "/gust/kussner_mps"          # the Kuessner gust states z_j (series kussner_1..J)
DIAGNOSTICS = "/diagnostics"
FLUTTER_DAMPING = "/flutter/damping_ratio"
FLUTTER_FREQUENCY = "/flutter/frequency_rad_s"
# a closed loop (wing_sim_controller in the loop): its command, the flap it moves, on/off, its sensors
CONTROL_FLAP = "/control/flap"
CONTROL_FLAP_COMMAND = "/control/flap/command_rad"
CONTROL_FLAP_ANGLE = "/control/flap/angle_rad"
CONTROL_ENABLED = "/control/enabled"
SENSOR_TIP_ACCELERATION = "/sensors/tip_acceleration_z_mps2"
SENSOR_TIP_RATES = "/sensors/tip_angular_rate_rad_s"
SENSOR_ROOT_MOMENT = "/sensors/root_bending_moment_nm"
