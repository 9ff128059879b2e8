"""The ROS 2 layers (rclpy): wing_sim_node, wing_sim_recorder, wing_sim_demo. The only modules that import rclpy."""
