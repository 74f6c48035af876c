# One Catch2 binary per library; each folder labels its tests (unit, scenario, conformance, vcan, dds, render).
foreach(sub robot control drives bus plugin hil)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
