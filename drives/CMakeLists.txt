# drives/: emulated Yaskawa SGD7S CANopen drives (CiA 301 + CiA 402) and the master the controller uses.
add_library(rapr_drives_api INTERFACE)
target_include_directories(rapr_drives_api INTERFACE ${PROJECT_SOURCE_DIR})
add_library(rapr::drives_api ALIAS rapr_drives_api)
