"""rosbag2 MCAP recorder and replay nodes and bag inspection tools."""
