# rapr::time — real-time pacing (absolute deadlines, SCHED_FIFO, mlockall) and timing statistics.
add_library(rapr_time STATIC realtime.cc)
add_library(rapr::time ALIAS rapr_time)
target_include_directories(rapr_time PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_time PRIVATE rapr::warnings)
