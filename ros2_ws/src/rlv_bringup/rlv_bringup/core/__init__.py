"""ROS-agnostic core of rlv_bringup (never imports rclpy or any *_msgs package)."""
