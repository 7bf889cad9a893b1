# Protocol tests: FrameDesc JSON, the stream messages, the knob table's schema and the docs
# generated from it. No GL, no HTTP.
add_executable(bodhi_protocol_tests JsonTest.cpp SchemaTest.cpp)
target_link_libraries(bodhi_protocol_tests PRIVATE bodhi_protocol bodhi_warnings GTest::gtest_main)
# The docs and the tree the tests read (PROTOCOL.md, openapi.yaml, the stray-range scan).
target_compile_definitions(bodhi_protocol_tests PRIVATE BODHI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(bodhi_protocol_tests DISCOVERY_TIMEOUT 60)
