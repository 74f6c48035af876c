# One Catch2 binary per library; each folder labels its tests (unit, scenario, conformance, vcan, dds,
# fit, image, sweep, soak). Every catch_discover_tests runs with -w NoTests: an entry that matches no test fails.
foreach(sub common robot control scene drives bus plugin tick sim split conform fit render sweep cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
