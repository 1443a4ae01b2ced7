# The `socnav` command: one executable, one file per subcommand.
add_executable(socnav
  main.cc
  cmd_maps.cc
  cmd_plan.cc
  cmd_bench.cc
  cmd_crowd.cc
  cmd_rollout.cc
  cmd_eval.cc
  cmd_render_episode.cc
  cmd_bench_env.cc
  cmd_bench_dwa.cc
  cmd_bench_learner.cc
  cmd_bench_train.cc
  cmd_train.cc
  cmd_sweep.cc
)
target_link_libraries(socnav PRIVATE socnav_engine socnav_learner CLI11::CLI11)
