include(CMakePackageConfigHelpers)
set(VIRESKILL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vireskill)

install(TARGETS vireskill vireskill_testing EXPORT vireskillTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(TARGET vireskill_ros)
  install(TARGETS vireskill_ros EXPORT vireskillTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(TARGET vireskill_mujoco)
  install(TARGETS vireskill_mujoco EXPORT vireskillTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/vireskill DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_BINARY_DIR}/generated/vireskill DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT vireskillTargets NAMESPACE vireskill:: DESTINATION ${VIRESKILL_CMAKE_DIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vireskillConfig.cmake.in
  ${PROJECT_BINARY_DIR}/vireskillConfig.cmake INSTALL_DESTINATION ${VIRESKILL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vireskillConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vireskillConfig.cmake ${PROJECT_BINARY_DIR}/vireskillConfigVersion.cmake
  DESTINATION ${VIRESKILL_CMAKE_DIR})

# A build tree can be consumed directly (find_package with vireskill_DIR=<build>).
export(EXPORT vireskillTargets NAMESPACE vireskill:: FILE ${PROJECT_BINARY_DIR}/vireskillTargets.cmake)
