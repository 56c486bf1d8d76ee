cmake_minimum_required(VERSION 3.21)
project(vireskill VERSION 0.2.0 LANGUAGES C CXX
        DESCRIPTION "LLM-based lifelong robot manipulation planning with skill memory")

# Global settings only when vireskill is the project being built: as a
# subproject (add_subdirectory, FetchContent) the parent's choices stand. The
# targets themselves require C++20 through target_compile_features.
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
  endif()
  # Shared libraries unless the builder says otherwise (-DBUILD_SHARED_LIBS=OFF).
  option(BUILD_SHARED_LIBS "Build shared libraries" ON)
endif()

option(VIRESKILL_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(VIRESKILL_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(VIRESKILL_BUILD_BENCHMARKS "Build the Google Benchmark suite" ${PROJECT_IS_TOP_LEVEL})
option(VIRESKILL_BUILD_PYTHON "Build the Python bindings (pybind11)" ${PROJECT_IS_TOP_LEVEL})
option(VIRESKILL_BUILD_MUJOCO "Build the MuJoCo world when MuJoCo is found" ON)
option(VIRESKILL_BUILD_ROS "Build the ROS 1 bridge when ROS 1 is found" ON)
option(VIRESKILL_USE_CCACHE "Use ccache when present" ON)

if(VIRESKILL_USE_CCACHE AND PROJECT_IS_TOP_LEVEL)
  find_program(VIRESKILL_CCACHE ccache)
  if(VIRESKILL_CCACHE)
    set(CMAKE_C_COMPILER_LAUNCHER ${VIRESKILL_CCACHE})
    set(CMAKE_CXX_COMPILER_LAUNCHER ${VIRESKILL_CCACHE})
  endif()
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(VireskillWarnings)
include(VireskillDependencies)

add_subdirectory(src)
add_subdirectory(capi)
if(VIRESKILL_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(VIRESKILL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VIRESKILL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

include(VireskillInstall)
