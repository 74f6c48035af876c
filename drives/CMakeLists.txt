# drives/: emulated Yaskawa SGD7S CANopen drives (CiA 301 + CiA 402) and the master the controller uses.
add_library(rapr_drives_api INTERFACE)
target_include_directories(rapr_drives_api INTERFACE ${PROJECT_SOURCE_DIR})
add_library(rapr::drives_api ALIAS rapr_drives_api)

# The protocol stack, the emulated drive, the master and the DriveSystem that joins them.
set(RAPR_DRIVES_SOURCES
  canopen/od.cc canopen/nmt.cc canopen/sync.cc canopen/emcy.cc canopen/heartbeat.cc
  canopen/sdo_server.cc canopen/sdo_client.cc canopen/pdo.cc canopen/memory_bus.cc
  cia402/state_machine.cc
  sgd7s/motor_model.cc sgd7s/sgd7s_node.cc
  master/master.cc master_side.cc
  drive_bank.cc canopen_drive_system.cc
)
list(TRANSFORM RAPR_DRIVES_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_library(rapr_drives STATIC ${RAPR_DRIVES_SOURCES})
target_link_libraries(rapr_drives PUBLIC rapr::drives_api PRIVATE rapr::warnings)
add_library(rapr::drives ALIAS rapr_drives)

# Tools around the drives, not in the runtime library: the conformance suite, the EDS writer and
# the single-node harness / links of `rapr node` and `rapr conform --bus`.
add_library(rapr_drives_tools STATIC
  tools/node_harness.cc tools/node_link.cc tools/marker_link.cc tools/node_server.cc
  tools/wall_link.cc tools/eds.cc tools/conformance.cc)
target_link_libraries(rapr_drives_tools PUBLIC rapr::drives PRIVATE rapr::warnings)
add_library(rapr::drives_tools ALIAS rapr_drives_tools)
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::drives rapr::drives_tools)
