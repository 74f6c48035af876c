# hil/bus/: the bus transports (in-process, SocketCAN, Cyclone DDS) behind one interface, and CAN timing.
add_library(rapr_bus STATIC
  transport.cc
  can_timing.cc
  inproc_transport.cc
  socketcan_transport.cc
  bus_spec.cc
  transport_port.cc
  fault_transport.cc
  bus_config.cc)
add_library(rapr::bus ALIAS rapr_bus)
target_include_directories(rapr_bus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_bus PUBLIC rapr::drives_api Threads::Threads PRIVATE yaml-cpp rapr::warnings)

# The Cyclone DDS config the DDS tests and benchmarks use: the shared one next to the clone, else the copy
# committed here.
if(EXISTS "${RAPR_SHARED_DIR}/dds/cyclonedds-loopback.xml")
  set(RAPR_DDS_LOOPBACK_XML "${RAPR_SHARED_DIR}/dds/cyclonedds-loopback.xml" CACHE INTERNAL "")
else()
  set(RAPR_DDS_LOOPBACK_XML "${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds-loopback.xml" CACHE INTERNAL "")
endif()

if(RAPR_WITH_DDS)
  # IDL -> C with idlc at build time.
  idlc_generate(TARGET rapr_bus_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/rapr_bus.idl WARNINGS no-implicit-extensibility)
  target_sources(rapr_bus PRIVATE dds_transport.cc)
  target_link_libraries(rapr_bus PUBLIC CycloneDDS::ddsc PRIVATE rapr_bus_idl)
  target_compile_definitions(rapr_bus PUBLIC RAPR_BUS_HAVE_DDS=1)
endif()
target_compile_definitions(rapr_bus PUBLIC RAPR_DDS_LOOPBACK_XML_STR="${RAPR_DDS_LOOPBACK_XML}")

# `rapr bench transports` and `rapr bus timing` (hil/cli/cmd_bus.cc) need this library.
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::bus)
