# Renderer tests. CPU-only maths and loading first; then GL tests on the machine's EGL device.
add_library(bodhi_test_scenes STATIC TestScenes.cpp)
target_link_libraries(bodhi_test_scenes PUBLIC bodhi_renderer GTest::gtest PRIVATE bodhi_warnings)

add_executable(bodhi_renderer_cpu_tests ShadingMathTest.cpp EnvironmentTest.cpp SceneLoaderTest.cpp GltfLimitsTest.cpp
    GltfPartsTest.cpp
    FrameGraphTest.cpp ShaderVariantsTest.cpp
    SceneLibraryTest.cpp LodTest.cpp)
target_compile_definitions(bodhi_renderer_cpu_tests PRIVATE BODHI_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_link_libraries(bodhi_renderer_cpu_tests PRIVATE bodhi_test_scenes bodhi_codec nlohmann_json::nlohmann_json
    TinyGLTF::TinyGLTF
    bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_renderer_cpu_tests DISCOVERY_TIMEOUT 60)

add_executable(bodhi_renderer_gl_tests GlTest.cpp GuardTest.cpp ComputeRasterTest.cpp JpegEncodeTest.cpp
    MaterialTest.cpp SkyLightTest.cpp TemporalTest.cpp)
target_link_libraries(bodhi_renderer_gl_tests PRIVATE bodhi_test_scenes bodhi_codec bodhi_jpeg_stream OpenGL::OpenGL bodhi_warnings
    GTest::gtest_main)
gtest_discover_tests(bodhi_renderer_gl_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(bodhi_golden_tests GoldenTest.cpp)
target_compile_definitions(bodhi_golden_tests PRIVATE BODHI_GOLDEN_DIR="${CMAKE_SOURCE_DIR}/tests/golden")
target_link_libraries(bodhi_golden_tests PRIVATE bodhi_renderer bodhi_codec bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_golden_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The loader's libFuzzer target (fuzz/gltf_fuzz.cpp), built by clang with ASan + UBSan in its own
# folder and run for 30 s over the seed corpus; skipped (77) where clang/libFuzzer are missing.
add_test(NAME GltfFuzz.TheLoaderSurvivesThirtySecondsOfLibFuzzer
         COMMAND ${CMAKE_SOURCE_DIR}/tools/fuzz.sh fuzz 30 fuzz_gltf)
set_tests_properties(GltfFuzz.TheLoaderSurvivesThirtySecondsOfLibFuzzer PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 600
    ENVIRONMENT "BODHI_FUZZ_BUILD_DIR=${CMAKE_BINARY_DIR}/fuzz-build")

# The assimp-testmodels glTF2 corpus: each model renders (64x48) or is refused as the table says.
add_executable(bodhi_gltf_corpus_tests GltfCorpusTest.cpp)
target_link_libraries(bodhi_gltf_corpus_tests PRIVATE bodhi_test_scenes bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_gltf_corpus_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# quality=auto on the CLI for a scene without a table entry falls back like the server does.
add_test(NAME cli_auto_quality_falls_back_like_the_server
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_auto_quality.py $<TARGET_FILE:bodhi>
    /usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf
    ${PROJECT_SOURCE_DIR}/accuracy/auto_default.json)
set_tests_properties(cli_auto_quality_falls_back_like_the_server PROPERTIES TIMEOUT 240)

# bodhi quality --from-sweep chooses from an earlier run's rows, not a new sweep.
add_test(NAME cli_quality_from_sweep_chooses_from_the_rows_it_reads
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_quality_from_sweep.py $<TARGET_FILE:bodhi>)
set_tests_properties(cli_quality_from_sweep_chooses_from_the_rows_it_reads PROPERTIES TIMEOUT 240)

# The documented header examples against one real frame.
add_executable(bodhi_doc_examples_tests DocExamplesTest.cpp)
target_compile_definitions(bodhi_doc_examples_tests PRIVATE BODHI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(bodhi_doc_examples_tests PRIVATE bodhi_renderer bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_doc_examples_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Speckles (isolated outlier pixels) and shimmer (flicker over a slow camera move) of the default
# frame (docs/accuracy.md "Speckles and shimmer").
add_executable(bodhi_speckle_tests SpeckleTest.cpp)
target_link_libraries(bodhi_speckle_tests PRIVATE bodhi_renderer bodhi_accuracy bodhi_test_scenes bodhi_warnings
                      GTest::gtest_main)
gtest_discover_tests(bodhi_speckle_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
