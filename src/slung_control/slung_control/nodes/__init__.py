"""rclpy node wrappers of slung_control."""
