# rapr::time — real-time pacing (absolute deadlines, SCHED_FIFO, mlockall) and timing statistics.
add_library(rapr_time STATIC realtime.cc rt_report_json.cc)
add_library(rapr::time ALIAS rapr_time)
target_include_directories(rapr_time PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_time PUBLIC nlohmann_json::nlohmann_json PRIVATE rapr::warnings)
