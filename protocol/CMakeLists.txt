# protocol: the wire format: FrameDesc / FrameImage as JSON, the stream messages and header, the
# knob table's schema and docs, the quality=auto table's file. Links neither GL nor HTTP: only
# the core types and nlohmann_json.
add_library(bodhi_protocol STATIC AutoQualityJson.cpp Json.cpp Schema.cpp Stream.cpp)
target_include_directories(bodhi_protocol PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_protocol PUBLIC bodhi_core nlohmann_json::nlohmann_json
  PRIVATE bodhi_warnings)
