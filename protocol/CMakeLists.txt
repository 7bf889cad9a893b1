# protocol: the FrameDesc / FrameImage schema, its JSON form and validation, and the WebSocket
# stream messages. Links neither GL nor HTTP: only nlohmann_json.
add_library(bodhi_protocol STATIC AutoQualityTable.cpp Json.cpp Knobs.cpp Paths.cpp SceneLimits.cpp
  Stream.cpp)
target_include_directories(bodhi_protocol PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_protocol PUBLIC nlohmann_json::nlohmann_json PRIVATE bodhi_warnings)
# quality=auto's table when no --auto-quality is given (written by `bodhi quality`).
target_compile_definitions(bodhi_protocol PRIVATE
  BODHI_DEFAULT_AUTO_QUALITY="${CMAKE_SOURCE_DIR}/accuracy/auto_default.json")
# The version of project(), for `bodhi --version` and GET /api/v1/info.
configure_file(Version.h.in ${CMAKE_BINARY_DIR}/generated/protocol/Version.h @ONLY)
target_include_directories(bodhi_protocol PUBLIC ${CMAKE_BINARY_DIR}/generated)
