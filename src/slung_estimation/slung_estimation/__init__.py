"""EKF estimator of drone and payload, offline bag replay."""
