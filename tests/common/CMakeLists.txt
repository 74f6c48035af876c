# rapr::test_common — helpers shared by the test binaries (tests/<lib>/).
# alloc_counter: replaces global operator new/delete to count allocations per thread. It is an OBJECT
# library so that the replaced operators are always linked into the test binary (a static archive
# member would only be pulled in by chance).
add_library(rapr_test_common OBJECT alloc_counter.cc)
target_include_directories(rapr_test_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_test_common PRIVATE rapr::warnings)
add_library(rapr::test_common ALIAS rapr_test_common)
