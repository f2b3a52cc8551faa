"""ROS-free core of slung_estimation: EKF models, van Loan discretization, the asynchronous estimator."""
