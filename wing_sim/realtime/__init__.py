"""Plain logic of the real-time simulation loop (no ROS): pacing, command checks, the parameter table."""
