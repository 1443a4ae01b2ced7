# A tiny ROS map_server map for the loader tests (see tests/envs/map_loaders_test.cc).
image: tiny_p2.pgm
resolution: 0.5
origin: [1.5, -2.0, 0.3]
negate: 1
occupied_thresh: 0.65
free_thresh: 0.196
