"""rclpy node wrappers of slung_sim."""
