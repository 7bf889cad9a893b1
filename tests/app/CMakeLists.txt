# The `bodhi` command line (app/): flags, help, version, exit codes. Renders nothing.
add_test(NAME app_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:bodhi>
  ${PROJECT_VERSION})
set_tests_properties(app_cli PROPERTIES TIMEOUT 60)

# `bodhi video` on a short rendered orbit (llvmpipe): H.264 decodes to SSIM >= 0.95 of the lossless
# frames in fewer bytes than JPEG 85; the GPU NV12 pass agrees with the CPU converter.
add_test(NAME app_video_h264_beats_jpeg_on_a_rendered_orbit
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/video_command_test.py $<TARGET_FILE:bodhi>)
set_tests_properties(app_video_h264_beats_jpeg_on_a_rendered_orbit PROPERTIES TIMEOUT 240)
