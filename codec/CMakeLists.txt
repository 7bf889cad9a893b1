# codec: image encoders/decoders (TurboJPEG, stb PNG, OpenEXR). Neither GL nor HTTP.
add_library(bodhi_codec STATIC ImageCodec.cpp Yuv.cpp)
target_include_directories(bodhi_codec PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_codec PRIVATE bodhi_warnings libjpeg-turbo::turbojpeg OpenEXR::OpenEXR stb)
# The pixel-independent parts of a JPEG stream (tables, header), shared by the GPU encoder and
# the tests: no dependencies at all.
add_library(bodhi_jpeg_stream STATIC JpegStream.cpp)
target_include_directories(bodhi_jpeg_stream PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_jpeg_stream PRIVATE bodhi_warnings)
# H.264 (libavcodec: NVENC where the GPU has an encoder, else libx264) and the NV12 layout it
# takes. Its own library: only the server, the load tester and their tests pull libavcodec in.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavutil)
add_library(bodhi_video STATIC Video.cpp)
target_include_directories(bodhi_video PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_video PUBLIC bodhi_codec PRIVATE bodhi_warnings PkgConfig::LIBAV)
