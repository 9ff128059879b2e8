"""rosbag2 (MCAP) bags of wing runs: reading, tables, analysis, conversion to rerun, recovery. No rclpy."""
