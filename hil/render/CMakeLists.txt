# rapr::render — headless images of the scene (OSMesa, loaded at run time, + MuJoCo's mjr_*), PNG
# (libpng), placement of the robot by IK/FK without simulation, plots (mjr_figure), the workspace and
# virtual-wall images and the HTML run report.
find_package(PNG REQUIRED)
add_library(rapr_render STATIC image.cc offscreen.cc markers.cc placement.cc robot_scene.cc plot.cc workspace_images.cc wall_images.cc report.cc)
target_include_directories(rapr_render PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${OSMESA_INCLUDE_DIRS})
target_link_libraries(rapr_render PUBLIC rapr::robot rapr::scene rapr::sim mujoco::mujoco PRIVATE PNG::PNG nlohmann_json::nlohmann_json
                      ${CMAKE_DL_LIBS} rapr::warnings)
add_library(rapr::render ALIAS rapr_render)
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::render)
