cmake_minimum_required(VERSION 3.25)
project(socnav LANGUAGES C CXX)

# Layers, each a library; dependencies point one way:
#   core <- envs <- engine <- learner <- apps/socnav.  Only learner/ includes torch.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(SOCNAV_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
if(SOCNAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(OpenMP REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)

# The repository root is the include root: #include "envs/grid.h".
include_directories(${CMAKE_SOURCE_DIR})
# Where the iGibson maps live by default (relative to the repository, as in a checkout).
add_compile_definitions(SOCNAV_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_subdirectory(core)
add_subdirectory(envs)
add_subdirectory(engine)
add_subdirectory(learner)
add_subdirectory(apps/socnav)
# `import socnav` (python/README.md): skipped when pybind11-dev / python3-dev are missing.
option(SOCNAV_PYTHON "Build the Python module (python/) when pybind11 is found" ON)
if(SOCNAV_PYTHON)
  add_subdirectory(python)
endif()

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
