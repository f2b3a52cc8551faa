"""rclpy nodes of slung_estimation."""
