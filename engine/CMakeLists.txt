# engine: running envs at scale -- benchmarks, rollouts, and (later) evaluation and training loops.
add_library(socnav_engine
  render.cc
)
target_link_libraries(socnav_engine PUBLIC socnav_envs)
