# The codecs: the image formats of codec/ (EXR, PNG, JPEG): round trips and refusals.
add_executable(bodhi_codec_tests CodecTest.cpp)
target_link_libraries(bodhi_codec_tests PRIVATE bodhi_codec bodhi_protocol bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_codec_tests DISCOVERY_TIMEOUT 60)
# H.264 and NV12 (libavcodec): encode -> decode round trips scored with the accuracy metrics.
add_executable(bodhi_video_tests VideoTest.cpp)
target_link_libraries(bodhi_video_tests PRIVATE bodhi_video bodhi_accuracy bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_video_tests DISCOVERY_TIMEOUT 60)
