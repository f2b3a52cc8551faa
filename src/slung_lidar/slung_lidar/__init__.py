"""Simulated Velodyne VLP-16 and the k-means payload tracker."""
