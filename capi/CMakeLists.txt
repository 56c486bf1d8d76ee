# vireskill::c — the stable C ABI (libvireskill_c.so). Built with hidden
# visibility: only the vsk_* functions marked VSK_API are exported
# (capi:exports checks the list).
# vireskill.h stands on its own (no generated include): its version macros
# are written in it, and must equal the project's.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/include/vireskill/vireskill.h _capi_header)
foreach(_part MAJOR MINOR PATCH)
  string(REGEX MATCH "#define VSK_VERSION_${_part} ([0-9]+)" _m "${_capi_header}")
  if(NOT CMAKE_MATCH_1 STREQUAL PROJECT_VERSION_${_part})
    message(FATAL_ERROR "vireskill.h says VSK_VERSION_${_part} ${CMAKE_MATCH_1}, the project is ${PROJECT_VERSION}: update the header")
  endif()
endforeach()
string(REGEX MATCH [[#define VSK_VERSION_STRING "([0-9.]+)"]] _m "${_capi_header}")
if(NOT CMAKE_MATCH_1 STREQUAL PROJECT_VERSION)
  message(FATAL_ERROR "vireskill.h says VSK_VERSION_STRING ${CMAKE_MATCH_1}, the project is ${PROJECT_VERSION}")
endif()

file(GLOB _capi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(vireskill_c ${_capi_sources})
add_library(vireskill::c ALIAS vireskill_c)
set_target_properties(vireskill_c PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME c
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  POSITION_INDEPENDENT_CODE ON)
target_include_directories(vireskill_c
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
# Hidden visibility keeps our own symbols in; the version script also keeps
# the C++ standard library's weak template instances out of the export table.
target_link_options(vireskill_c PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/vireskill_c.map -Wl,--no-undefined)
set_property(TARGET vireskill_c APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vireskill_c.map)
target_link_libraries(vireskill_c
  PRIVATE vireskill::vireskill $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:vireskill_warnings>)
# With the MuJoCo world, vsk_environment_create_mujoco and vsk_mujoco_task_suite work;
# without it they return VSK_EUNSUPPORTED (the ABI is the same either way).
vireskill_use_mujoco_world(vireskill_c)

install(TARGETS vireskill_c EXPORT vireskillTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/vireskill/vireskill.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vireskill)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/vireskill-c.pc.in ${PROJECT_BINARY_DIR}/vireskill-c.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/vireskill-c.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
