"""Rclpy helpers every slung node shares: parameters, QoS, diagnostics, stamps, entry points.

No physics here and nothing of the simulator: the flight nodes (tracker, EKF, controller, mixer,
trajectory) depend on this package and on ``slung_model`` only.
"""
