# The `socnav` command: one executable, one file per subcommand.
add_executable(socnav
  main.cc
  cmd_maps.cc
  cmd_plan.cc
  cmd_bench.cc
  cmd_crowd.cc
)
target_link_libraries(socnav PRIVATE socnav_engine CLI11::CLI11)
