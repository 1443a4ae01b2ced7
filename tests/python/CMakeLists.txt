# The Python module's tests (pytest through Debian's interpreter), one CTest test per file so
# that `ctest -j` runs them side by side. test_policy.py trains a checkpoint with `socnav train`
# and is labelled integration; the others are unit tests.
# scripts/setup.sh installs everything they need: when something is missing the suite gets one
# test that fails saying what, rather than fewer tests that pass.
function(socnav_python_tests_unavailable why)
  message(WARNING "socnav Python tests cannot run: ${why}")
  add_test(NAME python_tests_unavailable
           COMMAND sh -c "echo 'socnav Python tests cannot run: ${why} (run scripts/setup.sh)' >&2; exit 1")
endfunction()
if(NOT TARGET socnav_py_core)
  socnav_python_tests_unavailable("the module was not built (needs python3-dev and pybind11-dev)")
  return()
endif()
execute_process(COMMAND ${SOCNAV_PY_EXECUTABLE} -c "import pytest, numpy"
                RESULT_VARIABLE pytest_missing OUTPUT_QUIET ERROR_QUIET)
if(pytest_missing)
  socnav_python_tests_unavailable("needs python3-pytest and python3-numpy")
  return()
endif()

# The C++ loop test_alignment.py compares the Python loop with.
add_executable(socnav_py_replay replay_actions.cc)
target_link_libraries(socnav_py_replay PRIVATE socnav_engine)

file(GLOB py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(test_file ${py_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  set(label unit)
  if(test_name STREQUAL test_policy)
    set(label integration)
  endif()
  add_test(NAME python_${test_name}
           COMMAND ${SOCNAV_PY_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file})
  set_tests_properties(python_${test_name} PROPERTIES LABELS ${label} TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${SOCNAV_PY_DIR};SOCNAV=$<TARGET_FILE:socnav>;SOCNAV_PY_REPLAY=$<TARGET_FILE:socnav_py_replay>;OPENBLAS_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
endforeach()
