"""The ROS-free model of the vehicle: physical parameters, dynamics, actuation, frames.

Everything else builds on it: the simulator integrates these dynamics, the EKF linearizes them,
the controller and mixer use the actuation, and every package shares the rotations and frames.
"""
