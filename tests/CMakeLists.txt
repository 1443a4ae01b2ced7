# One GoogleTest binary per module; tests mirror the sources (tests/envs tests envs/ ...).
# Files named *_slow_test.cc go into a separate binary labelled `slow`, outside the default run.
include(GoogleTest)

function(socnav_module_tests module)
  file(GLOB fast CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc)
  file(GLOB slow CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_slow_test.cc)
  if(slow)
    list(REMOVE_ITEM fast ${slow})
  endif()
  foreach(kind fast slow)
    if(NOT ${kind})
      continue()
    endif()
    set(target test_${module})
    set(label unit)
    if(kind STREQUAL "slow")  # quoted: `slow` is also the list variable
      set(target test_${module}_slow)
      set(label slow)
    endif()
    if(kind STREQUAL "fast" AND (module STREQUAL cli OR module STREQUAL dist))
      set(label integration)
    endif()
    add_executable(${target} ${${kind}})
    target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock)
    target_compile_definitions(${target} PRIVATE
      SOCNAV_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
      SOCNAV_BINARY="$<TARGET_FILE:socnav>")
    gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

socnav_module_tests(core socnav_core OpenMP::OpenMP_CXX)
socnav_module_tests(envs socnav_envs)
find_package(GIF REQUIRED)  # the animation tests read GIFs back
socnav_module_tests(engine socnav_engine GIF::GIF)
socnav_module_tests(cli socnav_engine)
socnav_module_tests(learner socnav_learner)
# Data-parallel training (issue 18): the command-line tests start `socnav` ranks.
socnav_module_tests(dist socnav_learner)
foreach(t test_cli test_dist test_dist_slow)
  if(TARGET ${t})
    add_dependencies(${t} socnav)
  endif()
endforeach()

# pytest files run by Debian's /usr/bin/python3, one CTest test per file (named <prefix>_<file>)
# so that `ctest -j` runs them side by side.
function(add_pytest_files prefix folder label timeout environment)
  file(GLOB files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.py)
  foreach(test_file ${files})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME ${prefix}_${test_name}
             COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${test_file})
    set_tests_properties(${prefix}_${test_name} PROPERTIES LABELS ${label} TIMEOUT ${timeout}
      ENVIRONMENT "${environment}")
  endforeach()
endfunction()

# `socnav sweep` (apps/sweep/; python3-optuna, python3-pytest); SOCNAV names the binary under
# test.
add_pytest_files(sweep sweep integration 600
  "SOCNAV=$<TARGET_FILE:socnav>;OPENBLAS_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
# The analysis scripts under experiments/ (table1/table.py, ...), on made-up inputs.
add_pytest_files(experiments experiments unit 120 "PYTHONDONTWRITEBYTECODE=1")

# Google Benchmark kernels (not run by ctest): build/tests/bench_kernels --benchmark_filter=...
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc)
if(bench_sources)
  add_executable(bench_kernels ${bench_sources})
  target_link_libraries(bench_kernels PRIVATE socnav_engine benchmark::benchmark_main)
  target_compile_definitions(bench_kernels PRIVATE SOCNAV_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
endif()

# socnav crowd against the RVO2 library itself (experiments/rvo2/run.sh): RVO2's sources come
# from npm at run time, so the check needs the registry; labelled `slow` (out of the default
# run) and `rvo2`: `ctest --test-dir build -L rvo2`.
add_test(NAME rvo2_reference_trajectories
         COMMAND bash ${CMAKE_SOURCE_DIR}/experiments/rvo2/run.sh)
set_tests_properties(rvo2_reference_trajectories PROPERTIES
  LABELS "slow;rvo2" TIMEOUT 600
  ENVIRONMENT "SOCNAV=$<TARGET_FILE:socnav>")

# `import socnav` (python/): the pytest files of tests/python/, when the module is built.
add_subdirectory(python)

# tests/learner/sac_reference_test.cc checks the SAC update against a plain one written with torch.
find_package(Torch REQUIRED)
target_link_libraries(test_learner PRIVATE ${TORCH_LIBRARIES})
target_compile_options(test_learner PRIVATE ${TORCH_CXX_FLAGS})
