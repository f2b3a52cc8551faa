"""ROS-free core of slung_control: fractional operators, controllers, mixer, trajectories, PSO."""
