"""ROS-free core of slung_sim: dynamics, actuation, plant and sensors (no rclpy here)."""
