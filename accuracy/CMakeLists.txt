# accuracy: the Embree reference, image metrics, the quality sweep and quality=auto.
# CPU-only except the sweep, which drives the GL renderer.
add_library(bodhi_accuracy STATIC
    Metrics.cpp Reference.cpp IrradianceTable.cpp GltfBrdf.cpp PathTracer.cpp Relief.cpp Evaluation.cpp Sweep.cpp AutoQuality.cpp StressScenes.cpp
    ReferenceRun.cpp QualityRun.cpp ImageFiles.cpp CompareRun.cpp)
target_include_directories(bodhi_accuracy PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(bodhi_accuracy PRIVATE BODHI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(bodhi_accuracy
    PUBLIC bodhi_renderer bodhi_scene bodhi_protocol glm::glm
    PRIVATE bodhi_codec bodhi_warnings embree TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
            Threads::Threads)
