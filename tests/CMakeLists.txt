# One Catch2 binary per library; each folder labels its tests (unit, scenario, conformance, vcan, dds, render).
foreach(sub common robot control scene drives bus plugin sim split conform fit render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
