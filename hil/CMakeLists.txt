# hil/: transports, time, scenarios, logging, fitting, rendering and the `rapr` command line.
foreach(sub time bus sim split fit render cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
