# learner: SAC, its encoders and replay. The only module that includes torch, and only in
# sac.cc; every header here is torch-free.
find_package(Torch REQUIRED)
add_library(socnav_learner
  replay.cc
  rays.cc
  sac.cc
  bench.cc
  train.cc
  train_metrics.cc
  collector.cc
  paced_learner.cc
  run_folder.cc
  validation.cc
  sac_planner.cc
  tb_writer.cc
)
target_link_libraries(socnav_learner PUBLIC socnav_engine PRIVATE ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
# Torch's own flags (ABI, warnings) stay private to the library.
target_compile_options(socnav_learner PRIVATE ${TORCH_CXX_FLAGS})
