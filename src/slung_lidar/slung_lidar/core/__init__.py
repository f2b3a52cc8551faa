"""ROS-free core of slung_lidar: the VLP-16 model, ray casting, cloud layout, the tracker."""
