# plugin/: the robot's mathematics (Eigen only) and the MuJoCo plugin that hosts it.
add_subdirectory(robot)
add_subdirectory(control)
foreach(sub tick scene mujoco)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
