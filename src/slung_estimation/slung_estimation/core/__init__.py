"""ROS-free core of slung_estimation: EKF models, van Loan, the asynchronous estimator."""
