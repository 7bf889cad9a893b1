# The `bodhi` binary: subcommands over the renderer and the server.
add_executable(bodhi main.cpp RenderCommand.cpp BenchCommand.cpp)
target_link_libraries(bodhi PRIVATE bodhi_renderer bodhi_codec bodhi_warnings)
target_link_libraries(bodhi PRIVATE bodhi_accuracy)
if(TARGET bodhi_server)
  target_link_libraries(bodhi PRIVATE bodhi_server)
  target_compile_definitions(bodhi PRIVATE BODHI_HAVE_SERVER=1)
endif()
target_link_libraries(bodhi PRIVATE bodhi_loadtest)
