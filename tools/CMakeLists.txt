# Set-up tools: run by tools/setup.sh to build assets from packaged inputs.
add_executable(bodhi_make_scene make_default_scene.cpp)
target_link_libraries(bodhi_make_scene PRIVATE bodhi_scene bodhi_warnings stb)

# The irradiance-method table of docs/accuracy.md ("SH diffuse within 1%"); not built by default.
add_executable(bodhi_irradiance_methods EXCLUDE_FROM_ALL irradiance_methods.cpp)
target_link_libraries(bodhi_irradiance_methods PRIVATE bodhi_accuracy bodhi_warnings)
