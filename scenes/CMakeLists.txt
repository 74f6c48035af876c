# scenes/: robot description, MJCF models and scenario files (data only).
set(RAPR_ROBOT_YAML ${CMAKE_CURRENT_SOURCE_DIR}/robot/rapr9.yaml CACHE INTERNAL "")
