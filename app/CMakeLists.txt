# The `bodhi` binary: subcommands over the renderer, the server, the load tester and accuracy/.
# Every command line is CLI11 (Debian libcli11-dev, header-only); app/Cli.h holds the shared rules.
find_package(CLI11 REQUIRED)
# serve and loadtest parse in a library of their own: the tests and the fake server use it too.
add_library(bodhi_commands STATIC Cli.cpp ServeCommand.cpp)
target_include_directories(bodhi_commands PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_commands PUBLIC CLI11::CLI11 bodhi_protocol bodhi_server
  PRIVATE bodhi_warnings)
# Apart: clang 14 cannot build the load tester, and the sanitizer build links bodhi_commands.
add_library(bodhi_loadtest_command STATIC LoadtestCommand.cpp)
target_link_libraries(bodhi_loadtest_command PUBLIC bodhi_commands bodhi_loadtest
  PRIVATE bodhi_warnings)

add_executable(bodhi main.cpp RenderCommand.cpp BenchCommand.cpp ReferenceCommand.cpp
  QualityCommand.cpp CompareCommand.cpp VideoCommand.cpp)
target_link_libraries(bodhi PRIVATE bodhi_commands bodhi_loadtest_command bodhi_renderer bodhi_codec bodhi_video bodhi_accuracy
  bodhi_warnings)
