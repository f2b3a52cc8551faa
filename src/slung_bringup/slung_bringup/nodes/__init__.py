"""rclpy nodes of slung_bringup: recorder, player."""
