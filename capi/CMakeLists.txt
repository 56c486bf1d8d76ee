# vireskill::c — the stable C ABI (libvireskill_c.so). Built with hidden
# visibility: only the vsk_* functions marked VSK_API are exported
# (integration:capi_exports checks the list).
set(_capi_gen ${PROJECT_BINARY_DIR}/generated/capi)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/vireskill_version.h.in ${_capi_gen}/vireskill/vireskill_version.h @ONLY)

file(GLOB _capi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(vireskill_c SHARED ${_capi_sources})
add_library(vireskill::c ALIAS vireskill_c)
set_target_properties(vireskill_c PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME c
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  POSITION_INDEPENDENT_CODE ON)
target_include_directories(vireskill_c
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${_capi_gen}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
# Hidden visibility keeps our own symbols in; the version script also keeps
# the C++ standard library's weak template instances out of the export table.
target_link_options(vireskill_c PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/vireskill_c.map)
set_property(TARGET vireskill_c APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vireskill_c.map)
target_link_libraries(vireskill_c
  PRIVATE vireskill::vireskill $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:vireskill_warnings>)

install(TARGETS vireskill_c EXPORT vireskillTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/vireskill/vireskill.h ${_capi_gen}/vireskill/vireskill_version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vireskill)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/vireskill-c.pc.in ${PROJECT_BINARY_DIR}/vireskill-c.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/vireskill-c.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
