# rapr::sim — scenario files, target trajectories and the headless lockstep runner (logs, metrics).
add_library(rapr_sim STATIC scenario.cc trajectory.cc hil_session.cc metrics.cc tick_log.cc runner.cc log_reader.cc)
target_link_libraries(rapr_sim PUBLIC rapr::plugin rapr::drives rapr::time PRIVATE yaml-cpp nlohmann_json::nlohmann_json rapr::warnings)
target_compile_definitions(rapr_sim PRIVATE RAPR_VERSION_STR="${PROJECT_VERSION}")
add_library(rapr::sim ALIAS rapr_sim)
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::sim)
