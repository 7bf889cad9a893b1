# renderer: EGL + OpenGL 4.5 deferred pipeline. Never links HTTP.
# Every shader beside its pass is embedded: a new pass's shader needs no line here.
file(GLOB BODHI_SHADERS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
    gpu/Shared.h gpu/ShadingMath.h gpu/*.glsl
    passes/*.glsl passes/*.vert passes/*.frag passes/*.comp
    jpeg/*.glsl jpeg/*.comp video/*.comp)

# Scene loading and environment maths need no GL: a separate library the tests use directly.
find_package(meshoptimizer REQUIRED)
add_library(bodhi_scene STATIC scene/GltfLoader.cpp scene/VertexAttributes.cpp
    scene/gltf/Preflight.cpp scene/gltf/Sandbox.cpp scene/gltf/Accessors.cpp scene/gltf/Materials.cpp
    scene/gltf/Primitives.cpp scene/gltf/NodeTree.cpp scene/gltf/Placement.cpp scene/GltfWriter.cpp scene/Environment.cpp scene/Focus.cpp
    scene/SceneLibrary.cpp scene/Lod.cpp)
target_include_directories(bodhi_scene PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_scene PUBLIC glm::glm bodhi_core Threads::Threads PRIVATE bodhi_warnings TinyGLTF::TinyGLTF
    OpenEXR::OpenEXR stb meshoptimizer::meshoptimizer)

add_library(bodhi_renderer STATIC
    gl/EglContext.cpp gl/Gl.cpp gl/Readback.cpp
    SceneGpu.cpp SkyGpu.cpp EnvBrdf.cpp FrameSetup.cpp Pipeline.cpp Renderer.cpp StageReadback.cpp
    passes/ScreenPass.cpp passes/ViewPass.cpp passes/TemporalPass.cpp passes/ComputeRaster.cpp passes/GBufferPass.cpp passes/ShadowMomentsPass.cpp passes/SkyVisibilityPass.cpp passes/LightCullPass.cpp
    jpeg/JpegEncoder.cpp video/Nv12Pass.cpp)
bodhi_embed_shaders(TARGET bodhi_renderer NAMESPACE bodhi::gl SOURCES ${BODHI_SHADERS})
target_include_directories(bodhi_renderer PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(bodhi_renderer PRIVATE BODHI_ASSET_DIR="${BODHI_ASSET_DIR}")
target_link_libraries(bodhi_renderer PUBLIC bodhi_core bodhi_scene glm::glm
    PRIVATE bodhi_warnings bodhi_jpeg_stream Threads::Threads OpenGL::OpenGL OpenGL::EGL)
