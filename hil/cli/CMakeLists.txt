# The `rapr` executable. Each cmd_*.cc registers one family of subcommands (see command_registry.h).
file(GLOB RAPR_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
add_executable(rapr main.cc command_registry.cc ${RAPR_CLI_COMMANDS})
set_target_properties(rapr PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/hil)
target_compile_definitions(rapr PRIVATE RAPR_SOURCE_DIR_STR="${PROJECT_SOURCE_DIR}"
                                        RAPR_VERSION_STR="${PROJECT_VERSION}")
target_include_directories(rapr PRIVATE ${PROJECT_SOURCE_DIR})
# Libraries the command families use; families owned by other folders add theirs with
# target_link_libraries(rapr PRIVATE ...) from their own CMakeLists via RAPR_CLI_LIBS.
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::robot rapr::control)
get_property(_cli_libs GLOBAL PROPERTY RAPR_CLI_LIBS)
target_link_libraries(rapr PRIVATE ${_cli_libs} CLI11::CLI11 nlohmann_json::nlohmann_json rapr::warnings)
