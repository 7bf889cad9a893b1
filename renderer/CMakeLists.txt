# renderer: EGL + OpenGL 4.5 deferred pipeline. Never links HTTP.
set(BODHI_SHADERS
    shaders/Shared.h shaders/ShadingMath.h shaders/common.glsl
    passes/gbuffer.vert passes/gbuffer.frag passes/shadow_moments.vert passes/shadow_moments.frag
    passes/fullscreen.vert passes/shadow.glsl passes/diffuse.glsl passes/specular.glsl
    passes/reflection.glsl passes/light_cull.comp passes/composite.glsl passes/ssao.glsl
    passes/ssao_blur.glsl passes/post_grade.glsl passes/post_edge.glsl passes/view.glsl
    passes/gbuffer_surface.glsl passes/vertex_fetch.glsl passes/gbuffer_resolve.comp passes/vis_raster.comp passes/vis_clear.comp
    passes/shadow_moments_resolve.comp passes/sky_visibility.vert passes/sky_visibility.frag
    passes/sky_occlusion.glsl passes/sky_occlusion_up.glsl
    jpeg/jpeg_dct.comp jpeg/jpeg_huffman.comp jpeg/jpeg_stream.glsl jpeg/jpeg_stuff.comp jpeg/jpeg_pack.comp jpeg/jpeg_scan.comp jpeg/jpeg_gather.comp
    video/nv12.comp)

# Scene loading and environment maths need no GL: a separate library the tests use directly.
find_package(meshoptimizer REQUIRED)
add_library(bodhi_scene STATIC scene/GltfLoader.cpp scene/VertexAttributes.cpp
    scene/gltf/Preflight.cpp scene/gltf/Sandbox.cpp scene/gltf/Accessors.cpp scene/gltf/Materials.cpp
    scene/gltf/Primitives.cpp scene/gltf/NodeTree.cpp scene/gltf/Placement.cpp scene/GltfWriter.cpp scene/Environment.cpp scene/Focus.cpp
    scene/SceneLibrary.cpp scene/Lod.cpp)
target_include_directories(bodhi_scene PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_scene PUBLIC glm::glm bodhi_protocol Threads::Threads PRIVATE bodhi_warnings TinyGLTF::TinyGLTF
    OpenEXR::OpenEXR stb meshoptimizer::meshoptimizer)

add_library(bodhi_renderer STATIC
    gl/EglContext.cpp gl/Gl.cpp gl/Readback.cpp
    SceneGpu.cpp SkyGpu.cpp EnvBrdf.cpp FrameSetup.cpp Pipeline.cpp Renderer.cpp StageReadback.cpp
    passes/ScreenPass.cpp passes/ComputeRaster.cpp passes/GBufferPass.cpp passes/ShadowMomentsPass.cpp passes/SkyVisibilityPass.cpp passes/LightCullPass.cpp
    jpeg/JpegEncoder.cpp video/Nv12Pass.cpp)
bodhi_embed_shaders(TARGET bodhi_renderer NAMESPACE bodhi::gl SOURCES ${BODHI_SHADERS})
target_include_directories(bodhi_renderer PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(bodhi_renderer PRIVATE BODHI_ASSET_DIR="${BODHI_ASSET_DIR}")
target_link_libraries(bodhi_renderer PUBLIC bodhi_protocol bodhi_scene glm::glm
    PRIVATE bodhi_warnings bodhi_jpeg_stream Threads::Threads OpenGL::OpenGL OpenGL::EGL)
