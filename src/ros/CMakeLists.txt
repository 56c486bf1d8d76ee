# vireskill::ros: the ROS 1 bridge (docs/ros.md). Optional: built when ROS 1's
# roscpp, actionlib and tf2_ros are found with their message
# generators (Debian: scripts/packages.txt's ROS line). ROS stays PRIVATE: no
# ROS header appears in include/vireskill/ros/.
#
# Messages: control_msgs' FollowJointTrajectory and GripperCommand actions
# (wire-identical to control_msgs, which Debian does not package; a system
# control_msgs is used when present) and vireskill_msgs' services, generated
# at configure time with gencpp (they change rarely; editing one reconfigures),
# with the system's message headers regenerated for C++20 (msgs/generate.py).
# The generators are Debian's Python 3 modules: the system interpreter runs them.
find_program(VIRESKILL_ROS_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(_gencpp /usr/lib/gencpp/gen_cpp.py)
set(_genaction /usr/lib/actionlib_msgs/genaction.py)
set(_msgs_out ${CMAKE_CURRENT_BINARY_DIR}/msgs)
set(_msgs_src ${CMAKE_CURRENT_SOURCE_DIR}/msgs)

# Definitions: "<package>:<file>" for msgs/generate.py. The system's message
# headers are regenerated too (generate.py says why); an action becomes its
# seven messages first (actionlib's genaction).
set(_defs "")
foreach(pkg std_msgs geometry_msgs sensor_msgs trajectory_msgs actionlib_msgs tf2_msgs)
  file(GLOB _m /usr/share/${pkg}/msg/*.msg)
  foreach(f IN LISTS _m)
    list(APPEND _defs "${pkg}:${f}")
  endforeach()
endforeach()
foreach(pkg std_srvs tf2_msgs)
  file(GLOB _s /usr/share/${pkg}/srv/*.srv)
  foreach(f IN LISTS _s)
    list(APPEND _defs "${pkg}:${f}")
  endforeach()
endforeach()
# vireskill_ros_definitions(<package> <files...>): adds a package of ours (actions expanded).
macro(vireskill_ros_definitions package)
  foreach(def ${ARGN})
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${def})
    if(def MATCHES "\\.action$")
      execute_process(COMMAND ${VIRESKILL_ROS_PYTHON} ${_genaction} -o ${_msgs_out}/${package}/msg ${def}
                      RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_VARIABLE _err)
      if(_rc)
        message(FATAL_ERROR "genaction failed on ${def}: ${_err}")
      endif()
      get_filename_component(_name ${def} NAME_WE)
      foreach(part Action ActionGoal ActionResult ActionFeedback Goal Result Feedback)
        list(APPEND _defs "${package}:${_msgs_out}/${package}/msg/${_name}${part}.msg")
      endforeach()
    else()
      list(APPEND _defs "${package}:${def}")
    endif()
  endforeach()
endmacro()
if(NOT EXISTS /usr/include/control_msgs/FollowJointTrajectoryAction.h)
  vireskill_ros_definitions(control_msgs ${_msgs_src}/control_msgs/msg/JointTolerance.msg
                            ${_msgs_src}/control_msgs/msg/GripperCommand.msg
                            ${_msgs_src}/control_msgs/action/FollowJointTrajectory.action
                            ${_msgs_src}/control_msgs/action/GripperCommand.action)
endif()
vireskill_ros_definitions(vireskill_msgs ${_msgs_src}/vireskill_msgs/srv/ResetScene.srv
                          ${_msgs_src}/vireskill_msgs/srv/RunTask.srv)
set(_search "")
foreach(pkg std_msgs geometry_msgs sensor_msgs trajectory_msgs actionlib_msgs tf2_msgs)
  list(APPEND _search -I ${pkg}:/usr/share/${pkg}/msg)
endforeach()
list(APPEND _search -I control_msgs:${_msgs_src}/control_msgs/msg -I control_msgs:${_msgs_out}/control_msgs/msg)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_msgs_src}/generate.py)
execute_process(COMMAND ${VIRESKILL_ROS_PYTHON} ${_msgs_src}/generate.py ${_msgs_out}/include ${_search} ${_defs}
                RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_VARIABLE _err)
if(_rc)
  message(FATAL_ERROR "generating the ROS message headers failed: ${_err}")
endif()
# roscpp_serialization's own header has the same C++17-only rebind: a copy
# with allocator_traits shadows it (the include directory comes first).
file(READ /usr/include/ros/serialization.h _ser)
string(REPLACE "typename ContainerAllocator::template rebind<T>::other"
               "typename std::allocator_traits<ContainerAllocator>::template rebind_alloc<T>" _ser "${_ser}")
string(REGEX REPLACE "#include \"([a-z_]+\\.h)\"" "#include <ros/\\1>" _ser "${_ser}")
file(WRITE ${_msgs_out}/include/ros/serialization.h "${_ser}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS /usr/include/ros/serialization.h)
add_library(vireskill_ros_messages INTERFACE)
target_include_directories(vireskill_ros_messages SYSTEM INTERFACE $<BUILD_INTERFACE:${_msgs_out}/include>)
target_link_libraries(vireskill_ros_messages INTERFACE PkgConfig::VIRESKILL_ROS1)

# The link's helpers (message conversions, result mapping), compiled once for
# the library, the sim node and the unit tests: hidden inside vireskill::ros.
add_library(vireskill_ros_support OBJECT ros_support.cpp)
set_target_properties(vireskill_ros_support PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(vireskill_ros_support PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(vireskill_ros_support PUBLIC vireskill::vireskill vireskill_ros_messages nlohmann_json::nlohmann_json
                                            PRIVATE vireskill_warnings)

vireskill_component_library(vireskill_ros ros ros_link.cpp ros_config.cpp $<TARGET_OBJECTS:vireskill_ros_support>)
target_link_libraries(vireskill_ros
  PRIVATE
    $<BUILD_INTERFACE:vireskill_ros_messages>
    $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

# The nodes: vireskill_ros (train / evaluate / replay through a RosLink) and,
# with the MuJoCo world, vireskill_sim_ros (that world as a ROS robot).
# What both nodes share, compiled once.
add_library(vireskill_ros_node_common OBJECT nodes/node_common.cpp)
target_link_libraries(vireskill_ros_node_common PUBLIC vireskill::ros vireskill::vireskill vireskill_ros_messages
                                                       nlohmann_json::nlohmann_json vireskill_warnings)
target_include_directories(vireskill_ros_node_common PUBLIC ${PROJECT_SOURCE_DIR}/src)
add_executable(vireskill_ros_node nodes/bridge_node.cpp)
target_link_libraries(vireskill_ros_node PRIVATE vireskill_ros_node_common)
set_target_properties(vireskill_ros_node PROPERTIES OUTPUT_NAME vireskill_ros RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS vireskill_ros_node RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET vireskill_mujoco)
  add_executable(vireskill_sim_ros nodes/sim_node.cpp)
  target_link_libraries(vireskill_sim_ros PRIVATE vireskill_ros_node_common vireskill_ros_support vireskill::mujoco)
  set_target_properties(vireskill_sim_ros PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  install(TARGETS vireskill_sim_ros RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# A ROS package around the nodes, so roslaunch finds them:
# ROS_PACKAGE_PATH=<build>/ros (or <prefix>/share/vireskill/ros) roslaunch vireskill sim_pair.launch
set(_pkg ${PROJECT_BINARY_DIR}/ros/vireskill)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/package.xml ${_pkg}/package.xml @ONLY)
file(COPY ${CMAKE_CURRENT_SOURCE_DIR}/launch DESTINATION ${_pkg})
foreach(node vireskill_ros vireskill_sim_ros)
  file(CREATE_LINK ${PROJECT_BINARY_DIR}/bin/${node} ${_pkg}/${node} SYMBOLIC)
endforeach()
install(FILES ${_pkg}/package.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/vireskill/ros/vireskill)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/launch DESTINATION ${CMAKE_INSTALL_DATADIR}/vireskill/ros/vireskill)
install(CODE "foreach(node vireskill_ros vireskill_sim_ros)
  file(CREATE_LINK \${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/\${node}
       \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/vireskill/ros/vireskill/\${node} SYMBOLIC)
endforeach()")
