# Core tests: validation against the knob table. Link only bodhi_core: no GL, no HTTP, no JSON.
add_executable(bodhi_core_tests ValidateTest.cpp)
target_link_libraries(bodhi_core_tests PRIVATE bodhi_core bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_core_tests DISCOVERY_TIMEOUT 60)
