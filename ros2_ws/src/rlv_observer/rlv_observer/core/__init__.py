"""ROS-agnostic core of rlv_observer (never imports rclpy or any *_msgs package)."""
