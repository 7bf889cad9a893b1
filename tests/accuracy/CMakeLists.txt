# The accuracy tools are tested themselves: metrics against scikit-image values, the reference on
# scenes with known answers (CPU only), and a regression guard of the renderer's per-term error
# against the reference on the default scene (GL, llvmpipe here).
add_executable(bodhi_accuracy_tests
    MetricsTest.cpp ReferenceTest.cpp PathTracerTest.cpp AutoQualityTest.cpp CompareTest.cpp
    GltfBrdfTest.cpp IndependenceTest.cpp ReliefTest.cpp)
target_link_libraries(bodhi_accuracy_tests PRIVATE bodhi_accuracy bodhi_warnings GTest::gtest_main)
# IndependenceTest reads the sources it checks.
target_compile_definitions(bodhi_accuracy_tests PRIVATE BODHI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(bodhi_accuracy_tests DISCOVERY_TIMEOUT 60)

add_executable(bodhi_accuracy_gl_tests RegressionTest.cpp ReliefRegressionTest.cpp)
# RegressionTest reads the JSON `bodhi reference` writes.
target_link_libraries(bodhi_accuracy_gl_tests
    PRIVATE bodhi_accuracy bodhi_warnings GTest::gtest_main nlohmann_json::nlohmann_json)
gtest_discover_tests(bodhi_accuracy_gl_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 90)
