# rapr::sim — scenario files, target trajectories and the headless lockstep runner (logs, metrics).
add_library(rapr_sim STATIC scenario.cc trajectory.cc operator.cc metrics.cc runner.cc
                            log_schema.cc log_writer.cc log_reader.cc run_log.cc
                            session.cc controller_half.cc plant_half.cc inprocess_driver.cc
                            faults.cc fault_metrics.cc)
target_link_libraries(rapr_sim PUBLIC rapr::plugin rapr::tick rapr::drives rapr::bus rapr::time rapr::scene PRIVATE PkgConfig::ZSTD yaml-cpp nlohmann_json::nlohmann_json rapr::warnings)
target_compile_definitions(rapr_sim PRIVATE RAPR_VERSION_STR="${PROJECT_VERSION}")
add_library(rapr::sim ALIAS rapr_sim)
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::sim)
