"""The assembled aeroelastic system and its time marching: assembly, compiled kernel, actuator, Simulator, offline runs."""
