"""Plant simulator: Lagrangian drone + cable-suspended payload, attitude dynamics, mocap and IMU sensors."""
