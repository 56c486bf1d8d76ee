# One library, vireskill::vireskill, built from every module folder (shared
# unless BUILD_SHARED_LIBS is OFF). Each module folder is globbed, so adding a
# .cpp needs no edit here. The test fakes (testing/) are their own library,
# vireskill::testing, never part of the production one.
set(VIRESKILL_MODULES core voxel motion lmp models memory planning reflect loop bridge)
set(_sources "")
foreach(m IN LISTS VIRESKILL_MODULES)
  file(GLOB _m CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/*.cpp)
  list(APPEND _sources ${_m})
endforeach()

add_library(vireskill ${_sources})
add_library(vireskill::vireskill ALIAS vireskill)
# Generated sources: the planner's prompt templates, embedded at build time.
include(${CMAKE_CURRENT_SOURCE_DIR}/planning/prompts.cmake)
set_target_properties(vireskill PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME vireskill POSITION_INDEPENDENT_CODE ON
  # Only what carries VIRESKILL_EXPORT leaves the shared library; the version
  # script also keeps the standard library's template instances in
  # (capi:exports / integration:library_exports check the lists).
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# vireskill_export_namespace_only(<target>): a shared library of ours exports
# the vireskill namespace's marked symbols only (vireskill.map).
function(vireskill_export_namespace_only target)
  get_target_property(_type ${target} TYPE)
  if(_type STREQUAL "SHARED_LIBRARY")
    # --no-undefined: a symbol another library hides fails this link, not a user's.
    target_link_options(${target} PRIVATE -Wl,--version-script=${PROJECT_SOURCE_DIR}/src/vireskill.map
                        -Wl,--no-undefined)
    set_property(TARGET ${target} APPEND PROPERTY LINK_DEPENDS ${PROJECT_SOURCE_DIR}/src/vireskill.map)
  endif()
endfunction()
vireskill_export_namespace_only(vireskill)

# vireskill_component_library(<target> <export name> <sources...>): one of the
# optional libraries beside the core (vireskill::<export name>): versioned,
# hidden by default, the namespace's marked symbols exported, the core linked
# publicly and the warnings privately. Callers add their private dependencies.
function(vireskill_component_library target export_name)
  add_library(${target} ${ARGN})
  add_library(vireskill::${export_name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
    EXPORT_NAME ${export_name} POSITION_INDEPENDENT_CODE ON
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  vireskill_export_namespace_only(${target})
  target_link_libraries(${target} PUBLIC vireskill::vireskill PRIVATE $<BUILD_INTERFACE:vireskill_warnings>)
endfunction()

include(GenerateExportHeader)
set(_gen ${PROJECT_BINARY_DIR}/generated/vireskill)
generate_export_header(vireskill BASE_NAME VIRESKILL EXPORT_FILE_NAME ${_gen}/export.hpp)
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${_gen}/version.hpp @ONLY)

target_include_directories(vireskill
  PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(vireskill PUBLIC cxx_std_20)
# Calls between the library's own exported functions bind directly (no PLT,
# and inlining within a file): the interpreter's value accessors are such calls.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(vireskill PRIVATE -fno-semantic-interposition)
endif()
target_link_libraries(vireskill
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE
    $<BUILD_INTERFACE:vireskill_warnings>
    $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
    $<BUILD_INTERFACE:SQLite::SQLite3>
    $<BUILD_INTERFACE:PostgreSQL::PostgreSQL>
    $<BUILD_INTERFACE:CURL::libcurl>
    $<BUILD_INTERFACE:fcl>
    $<BUILD_INTERFACE:ccd>
    $<BUILD_INTERFACE:vireskill_ompl>
    $<BUILD_INTERFACE:vireskill_urdfdom>
    $<BUILD_INTERFACE:PkgConfig::STB>)
if(OpenMP_CXX_FOUND)
  target_link_libraries(vireskill PRIVATE $<BUILD_INTERFACE:OpenMP::OpenMP_CXX>)
endif()

# vireskill::testing: the fakes for users' tests and ours (vireskill/testing/).
file(GLOB _testing_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/testing/*.cpp)
vireskill_component_library(vireskill_testing testing ${_testing_sources})
target_link_libraries(vireskill_testing PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

# The MuJoCo world is a separate library (vireskill::mujoco), built only when MuJoCo is found.
if(VIRESKILL_BUILD_MUJOCO AND mujoco_FOUND)
  add_subdirectory(sim)
endif()

# vireskill_use_mujoco_world(<target>): links the MuJoCo world when it is
# built and defines VIRESKILL_HAVE_MUJOCO to 1 or 0 (the C ABI and the Python
# extension have the same surface either way; without it they say so).
function(vireskill_use_mujoco_world target)
  if(TARGET vireskill_mujoco)
    target_link_libraries(${target} PRIVATE vireskill::mujoco)
    target_compile_definitions(${target} PRIVATE VIRESKILL_HAVE_MUJOCO=1)
  else()
    target_compile_definitions(${target} PRIVATE VIRESKILL_HAVE_MUJOCO=0)
  endif()
endfunction()

# The ROS 1 bridge (vireskill::ros and its nodes), built when ROS 1 and its
# message generators are found (docs/ros.md).
if(VIRESKILL_BUILD_ROS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(VIRESKILL_ROS1 QUIET IMPORTED_TARGET roscpp actionlib tf2_ros)
  if(VIRESKILL_ROS1_FOUND AND EXISTS /usr/lib/gencpp/gen_cpp.py AND EXISTS /usr/lib/actionlib_msgs/genaction.py
     AND EXISTS /usr/share/trajectory_msgs/msg/JointTrajectory.msg AND EXISTS /usr/include/std_srvs/Trigger.h
     AND EXISTS /usr/include/sensor_msgs/Image.h)
    find_program(VIRESKILL_ROSBAG rosbag)  # the nodes record bags with `rosbag record`
    add_subdirectory(ros)
    message(STATUS "vireskill: the ROS 1 bridge is built (roscpp ${VIRESKILL_ROS1_roscpp_VERSION})")
  else()
    message(STATUS "vireskill: ROS 1 not found; the ROS bridge is not built (scripts/setup installs it)")
  endif()
endif()

# The command line (after the MuJoCo world, which it drives).
add_subdirectory(cli)
