# engine: running envs at scale -- local planners (trivial policies, DWA, the teachers), global
# replanning, evaluation, episode records, trajectory files and rendering. The training loop
# lives in learner/.
add_library(socnav_engine
  render.cc
  font.cc
  episode_render.cc
  report.cc
  animation.cc
  policies.cc
  policy_registry.cc
  takeover.cc
  records.cc
  progress.cc
  replanner.cc
  dwa.cc
  eval.cc
  eval_folder.cc
  trajectories.cc
  hdf5.cc
)
target_link_libraries(socnav_engine PUBLIC socnav_envs)
# Trajectory files (engine/hdf5.h): the HDF5 C library only, through our own wrapper.
find_package(HDF5 REQUIRED COMPONENTS C)
if(TARGET hdf5::hdf5)
  target_link_libraries(socnav_engine PUBLIC hdf5::hdf5)
else()
  target_include_directories(socnav_engine PUBLIC ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
  target_link_libraries(socnav_engine PUBLIC ${HDF5_C_LIBRARIES})
  target_compile_definitions(socnav_engine PUBLIC ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
endif()
# Animated episodes (engine/animation.h): Debian's giflib.
find_package(GIF REQUIRED)
target_link_libraries(socnav_engine PRIVATE GIF::GIF)
