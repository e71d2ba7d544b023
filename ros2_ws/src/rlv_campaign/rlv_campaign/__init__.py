"""Monte Carlo campaigns of the RLV re-entry closed loop (ROS-free; runs on Dask)."""
