# Every third-party dependency is found here, in one place (scripts/setup
# installs them). Eigen is PUBLIC (it appears in our headers); everything else
# is PRIVATE to the library and never appears in include/vireskill/.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)  # libpq (libpq-dev): the fleet skill store
find_package(CURL REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(ccd REQUIRED)
find_package(ompl REQUIRED)
find_package(urdfdom REQUIRED)  # liburdfdom-dev: RobotModel::from_urdf_*
find_package(OpenMP)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)  # libstb-dev: compiled stb_image(_write)

# OMPL 1.5 exports no imported target: wrap it. Only libompl.so is linked;
# OMPL_LIBRARIES also lists Boost .so paths we do not use (docs/architecture.md,
# "Build and packaging").
if(NOT TARGET vireskill_ompl)
  add_library(vireskill_ompl INTERFACE)
  list(GET OMPL_LIBRARIES 0 _vireskill_ompl_lib)
  target_include_directories(vireskill_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(vireskill_ompl INTERFACE ${_vireskill_ompl_lib})
endif()

# urdfdom's config gives variables, not usable targets (its libraries and
# console_bridge's): wrap them as one.
if(NOT TARGET vireskill_urdfdom)
  add_library(vireskill_urdfdom INTERFACE)
  target_include_directories(vireskill_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
  target_link_libraries(vireskill_urdfdom INTERFACE ${urdfdom_LIBRARIES})
endif()

if(VIRESKILL_BUILD_MUJOCO)
  find_package(mujoco 2.2 QUIET)
  if(mujoco_FOUND)
    message(STATUS "vireskill: MuJoCo ${mujoco_VERSION} found; building vireskill::mujoco")
    # LIBERO's object XMLs are read with tinyxml2 (the parser MuJoCo itself uses).
    find_package(tinyxml2 REQUIRED)
  else()
    message(STATUS "vireskill: MuJoCo not found; the MuJoCo world is not built")
  endif()
endif()
