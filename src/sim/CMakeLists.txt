# vireskill::mujoco: the MuJoCo tabletop world (optional; built when MuJoCo is found).
# MuJoCo, GL/EGL/OSMesa, nlohmann-json and stb stay PRIVATE: no header of theirs
# appears in include/vireskill/sim/.
find_package(OpenGL COMPONENTS EGL)
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIRESKILL_OSMESA QUIET IMPORTED_TARGET osmesa)
pkg_check_modules(VIRESKILL_STB REQUIRED IMPORTED_TARGET stb)

file(GLOB _sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
vireskill_component_library(vireskill_mujoco mujoco ${_sim_sources})
target_link_libraries(vireskill_mujoco
  PRIVATE
    $<BUILD_INTERFACE:mujoco::mujoco>
    $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
    $<BUILD_INTERFACE:PkgConfig::VIRESKILL_STB>
    $<BUILD_INTERFACE:tinyxml2::tinyxml2>
    ${CMAKE_DL_LIBS})
# EGL and OSMesa are opened at run time (dlopen), not linked: only their headers are used
# (gl_context.cpp explains why).
if(OPENGL_EGL_INCLUDE_DIRS OR EXISTS /usr/include/EGL/egl.h)
  target_compile_definitions(vireskill_mujoco PRIVATE VIRESKILL_SIM_HAVE_EGL=1)
endif()
if(VIRESKILL_OSMESA_FOUND)
  target_include_directories(vireskill_mujoco PRIVATE ${VIRESKILL_OSMESA_INCLUDE_DIRS})
  target_compile_definitions(vireskill_mujoco PRIVATE VIRESKILL_SIM_HAVE_OSMESA=1)
endif()

# The task suite: found in the source tree from a build, in share/ once installed,
# or wherever VIRESKILL_TASKS_DIR points.
target_compile_definitions(vireskill_mujoco PRIVATE
  VIRESKILL_SIM_BUILD_TASKS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tasks"
  VIRESKILL_SIM_INSTALL_TASKS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/vireskill/tasks")
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tasks/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vireskill/tasks)
# LIBERO's object XMLs (MIT), for scenes built from BDDL files; VIRESKILL_LIBERO_ASSETS overrides.
target_compile_definitions(vireskill_mujoco PRIVATE
  VIRESKILL_SIM_BUILD_LIBERO_ASSETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/libero_assets"
  VIRESKILL_SIM_INSTALL_LIBERO_ASSETS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/vireskill/libero_assets")
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/libero_assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vireskill/libero_assets)
