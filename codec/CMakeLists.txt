# codec: image encoders/decoders (TurboJPEG, stb PNG, OpenEXR). Neither GL nor HTTP.
add_library(bodhi_codec STATIC ImageCodec.cpp)
target_include_directories(bodhi_codec PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_codec PRIVATE bodhi_warnings libjpeg-turbo::turbojpeg OpenEXR::OpenEXR stb)
