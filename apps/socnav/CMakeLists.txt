# The `socnav` command, one file per subcommand, built twice:
#   socnav        links no torch and starts in milliseconds; the commands that run a network
#                 (train, average, export, checkpoint, bench learner|train) and any `sac:`
#                 planner re-exec
#   socnav-learn  beside it: the same commands with the learner (libtorch) linked in.
set(socnav_commands
  cmd_maps.cc
  cmd_plan.cc
  cmd_bench.cc
  cmd_crowd.cc
  cmd_rollout.cc
  cmd_eval.cc
  cmd_render_episode.cc
  cmd_report.cc
  cmd_bench_env.cc
  cmd_bench_dwa.cc
  cmd_bench_render.cc
  cmd_sweep.cc
)
# The commit the binaries are built from (socnav --version), refreshed at every build.
set(version_cc ${CMAKE_CURRENT_BINARY_DIR}/version.cc)
add_custom_target(socnav_version_file
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${version_cc}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${version_cc} VERBATIM)
add_library(socnav_commands OBJECT ${socnav_commands} ${version_cc})
add_dependencies(socnav_commands socnav_version_file)
target_link_libraries(socnav_commands PRIVATE socnav_engine CLI11::CLI11)

add_executable(socnav-learn main.cc cmd_train.cc cmd_export.cc cmd_checkpoint.cc
  cmd_bench_learner.cc cmd_bench_train.cc)
target_compile_definitions(socnav-learn PRIVATE SOCNAV_WITH_LEARNER)
target_link_libraries(socnav-learn PRIVATE socnav_commands socnav_learner CLI11::CLI11)

add_executable(socnav main.cc learner_forward.cc)
target_link_libraries(socnav PRIVATE socnav_commands socnav_engine CLI11::CLI11)
# Building socnav builds the learner beside it.
add_dependencies(socnav socnav-learn)
