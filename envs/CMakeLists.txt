# envs: the world model -- maps, planning on grids, robot, crowds, sensing, the batched env.
add_library(socnav_envs
  grid.cc
  grid_ops.cc
  map_loaders.cc
  floorplan.cc
  generators.cc
  scenes.cc
  astar.cc
  global_planner.cc
  episode.cc
  robot.cc
  obstacles.cc
  orca.cc
  sensor.cc
  rewards.cc
  crowd.cc
  social_metrics.cc
  sfm.cc
  groups.cc
  map_belief.cc
  layout_prefetch.cc
  batch_env.cc
  observation.cc
)
target_link_libraries(socnav_envs PUBLIC socnav_core Eigen3::Eigen OpenMP::OpenMP_CXX)
