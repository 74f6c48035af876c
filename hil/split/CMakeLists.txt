# rapr::split — `rapr plant` / `rapr controller`: the HIL loop split over real buses, lockstep or real
# time, peer-loss safe stop, log comparison with the in-process run.
add_library(rapr_split STATIC lockstep_bus.cc plant.cc controller.cc inprocess_pair.cc
                              log_compare.cc reference_run.cc external_plant.cc
                              split_faults.cc)
target_compile_definitions(rapr_split PRIVATE RAPR_VERSION_STR="${PROJECT_VERSION}")
add_library(rapr::split ALIAS rapr_split)
target_include_directories(rapr_split PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_split PUBLIC rapr::sim rapr::tick rapr::time rapr::bus rapr::drives rapr::plugin Threads::Threads
                                 PRIVATE nlohmann_json::nlohmann_json rapr::warnings)
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::split)
