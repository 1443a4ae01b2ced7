# learner: SAC, its encoders and replay. The only module that includes torch: networks.cc,
# tensor_util.cc, optim_step.cc and sac.cc (SAC), dist.cc (c10d); every header but networks.h,
# tensor_util.h and optim_step.h (internal) is torch-free.
find_package(Torch REQUIRED)
find_package(OpenSSL REQUIRED)  # libcrypto: SHA-256 of the parameters (checkpoint info)
# Gloo (libgloo-dev), which Debian's libtorch_cpu links: c10d's ProcessGroupGloo needs its headers.
find_library(GLOO_LIBRARY gloo REQUIRED)
find_library(GLOG_LIBRARY glog REQUIRED)  # libgoogle-glog-dev (libtorch-dev's): c10d's logging
add_library(socnav_learner
  replay.cc
  rays.cc
  networks.cc
  checkpoint_format.cc
  shard_pool.cc
  optim_step.cc
  tensor_util.cc
  sac.cc
  checkpoint_info.cc
  bench.cc
  train_config.cc
  train.cc
  train_metrics.cc
  collector.cc
  curriculum.cc
  paced_learner.cc
  run_folder.cc
  validation.cc
  sac_planner.cc
  tb_writer.cc
  dist.cc
  dist_launch.cc
)
# c10d's Gloo header is empty unless USE_C10D_GLOO is defined (as torch's own build does).
set_source_files_properties(dist.cc PROPERTIES COMPILE_DEFINITIONS USE_C10D_GLOO)
target_link_libraries(socnav_learner PUBLIC socnav_engine PRIVATE ${TORCH_LIBRARIES} ${GLOO_LIBRARY}
  ${GLOG_LIBRARY} OpenSSL::Crypto ${CMAKE_DL_LIBS})
# Torch's own flags (ABI, warnings) stay private to the library.
target_compile_options(socnav_learner PRIVATE ${TORCH_CXX_FLAGS})
