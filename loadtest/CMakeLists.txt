# loadtest: `bodhi loadtest`, a Beast/Asio client that drives a server (or nginx in front of
# several) with WebSocket sessions and REST renders. Talks to the server over the wire only.
add_library(bodhi_loadtest STATIC Loadtest.cpp Run.cpp)
target_include_directories(bodhi_loadtest PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(bodhi_loadtest PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
target_link_libraries(bodhi_loadtest
  PUBLIC bodhi_protocol nlohmann_json::nlohmann_json
  PRIVATE Boost::headers Threads::Threads bodhi_warnings)
