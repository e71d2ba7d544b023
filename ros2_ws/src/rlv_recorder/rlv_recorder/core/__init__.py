"""ROS-agnostic core of rlv_recorder (never imports rclpy or any *_msgs package)."""
