"""Closed-loop control of the wing: sensors, controller files, LQG design, linear analysis, closed-loop runs (no ROS)."""
