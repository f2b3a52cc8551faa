"""Plant simulator: drone + cable-suspended payload, attitude dynamics, mocap and IMU."""
