"""ROS-agnostic core of rlv_analysis (never imports rclpy or any *_msgs package)."""
