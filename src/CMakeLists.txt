# One shared library, vireskill::vireskill, built from every module folder.
# Each module folder is globbed, so adding a .cpp needs no edit here.
set(VIRESKILL_MODULES core voxel motion lmp models memory planning reflect loop testing)
set(_sources "")
foreach(m IN LISTS VIRESKILL_MODULES)
  file(GLOB _m CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/*.cpp)
  list(APPEND _sources ${_m})
endforeach()

add_library(vireskill SHARED ${_sources})
add_library(vireskill::vireskill ALIAS vireskill)
# Generated sources: the planner's prompt templates, embedded at build time.
include(${CMAKE_CURRENT_SOURCE_DIR}/planning/prompts.cmake)
set_target_properties(vireskill PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME vireskill POSITION_INDEPENDENT_CODE ON)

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
target_link_libraries(vireskill
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE
    $<BUILD_INTERFACE:vireskill_warnings>
    $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
    $<BUILD_INTERFACE:SQLite::SQLite3>
    $<BUILD_INTERFACE:CURL::libcurl>
    $<BUILD_INTERFACE:fcl>
    $<BUILD_INTERFACE:ccd>
    $<BUILD_INTERFACE:vireskill_ompl>
    $<BUILD_INTERFACE:PkgConfig::STB>)
if(OpenMP_CXX_FOUND)
  target_link_libraries(vireskill PRIVATE $<BUILD_INTERFACE:OpenMP::OpenMP_CXX>)
endif()

# The MuJoCo world is a separate library (vireskill::mujoco), built only when MuJoCo is found.
if(VIRESKILL_BUILD_MUJOCO AND mujoco_FOUND)
  add_subdirectory(sim)
endif()

# The command line (after the MuJoCo world, which it drives).
add_subdirectory(cli)
