# Set-up tools: run by tools/setup.sh to build assets from packaged inputs.
add_executable(bodhi_make_scene make_default_scene.cpp)
target_link_libraries(bodhi_make_scene PRIVATE bodhi_scene bodhi_warnings stb)
