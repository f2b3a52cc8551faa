"""ROS-free core of slung_bringup: scenarios, bag I/O, metrics, reports."""
