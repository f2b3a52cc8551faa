"""rclpy nodes of slung_lidar: vlp16, tracker."""
