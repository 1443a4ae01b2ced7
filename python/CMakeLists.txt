# The Python module (`import socnav`, python/README.md): two pybind11 extensions in the package
# folder <build>/python/socnav/ beside links to the package's .py files.
#   socnav._core     the BatchEnv, maps, evaluation; links socnav_engine (no torch)
#   socnav._learner  the SAC policy; links socnav_learner (torch), imported only by Policy
# Skipped, with a message, when Debian's python3-dev or pybind11-dev is missing.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter (the one python3-numpy and python3-torch belong to), not PATH's.
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "socnav Python module: skipped (needs python3-dev and pybind11-dev)")
  return()
endif()
message(STATUS "socnav Python module: for ${Python_EXECUTABLE} (${Python_VERSION})")

# Static libraries linked into shared modules must be position-independent.
set_target_properties(socnav_core socnav_envs socnav_engine PROPERTIES
                      POSITION_INDEPENDENT_CODE ON)

set(SOCNAV_PY_PACKAGE ${CMAKE_CURRENT_BINARY_DIR}/socnav)
# For tests/python/: where the package is and which interpreter runs it.
set(SOCNAV_PY_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
set(SOCNAV_PY_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)
file(MAKE_DIRECTORY ${SOCNAV_PY_PACKAGE})
# The package's Python files are linked, so edits show without a rebuild.
file(GLOB py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/socnav/*.py)
foreach(f ${py_sources})
  get_filename_component(name ${f} NAME)
  file(CREATE_LINK ${f} ${SOCNAV_PY_PACKAGE}/${name} SYMBOLIC)
endforeach()

# socnav_python_extension(<target> <module name> sources...)
function(socnav_python_extension target module)
  pybind11_add_module(${target} ${ARGN})
  set_target_properties(${target} PROPERTIES
                        LIBRARY_OUTPUT_DIRECTORY ${SOCNAV_PY_PACKAGE}
                        OUTPUT_NAME ${module})
endfunction()

socnav_python_extension(socnav_py_core _core src/module_core.cc src/common.cc)
target_link_libraries(socnav_py_core PRIVATE socnav_engine)

if(TARGET socnav_learner)
  set_target_properties(socnav_learner PROPERTIES POSITION_INDEPENDENT_CODE ON)
  socnav_python_extension(socnav_py_learner _learner src/module_learner.cc src/common.cc)
  target_link_libraries(socnav_py_learner PRIVATE socnav_learner)
endif()
