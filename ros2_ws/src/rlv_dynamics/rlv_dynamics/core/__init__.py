"""ROS-agnostic core of rlv_dynamics (never imports rclpy or any *_msgs package)."""
