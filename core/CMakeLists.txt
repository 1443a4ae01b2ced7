# core: errors, configuration, random streams, image and file I/O. No simulation here.
add_library(socnav_core
  config.cc
  files.cc
  image.cc
)
target_link_libraries(socnav_core PUBLIC yaml-cpp nlohmann_json::nlohmann_json PRIVATE PNG::PNG)
