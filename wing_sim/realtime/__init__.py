"""Plain logic of the real-time simulation loop (no ROS): pacing, lockstep, command checks, the parameter
table, health and diagnostics verdicts, node identity, the rerun sink and the node's command line."""
