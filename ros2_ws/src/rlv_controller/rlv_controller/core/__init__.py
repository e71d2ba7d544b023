"""ROS-agnostic core of rlv_controller (never imports rclpy or any *_msgs package)."""
