"""Bag analysis: metrics and plots (ROS-free)."""
