# rapr sweep (scripts/rapr-sweep, hil/sweep): Python tests run by Debian's python3 with Dask
# (python3-distributed). Label `sweep`; the Dask cases share one work folder and run serially.
if(TARGET rapr AND EXISTS /usr/bin/python3)
  set(_w ${CMAKE_CURRENT_BINARY_DIR}/work)
  foreach(case design src bad tiny kill resume)
    add_test(NAME sweep_${case}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.py ${case}
                     $<TARGET_FILE:rapr> ${_w})
    set_tests_properties(sweep_${case} PROPERTIES LABELS "sweep" TIMEOUT 240 RESOURCE_LOCK sweep_dask)
  endforeach()
  set_tests_properties(sweep_kill PROPERTIES DEPENDS sweep_tiny)
endif()
