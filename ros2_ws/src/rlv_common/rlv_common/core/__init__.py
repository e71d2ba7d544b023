"""ROS-agnostic core of rlv_common (never imports rclpy or any *_msgs package)."""
