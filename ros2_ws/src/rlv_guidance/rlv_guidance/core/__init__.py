"""ROS-agnostic core of rlv_guidance (never imports rclpy or any *_msgs package)."""
