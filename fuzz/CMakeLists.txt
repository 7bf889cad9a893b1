# libFuzzer targets (clang only, with ASan + UBSan: configure with -DBODHI_FUZZ=ON, see
# tools/fuzz.sh, which builds every target registered here and runs each for a bounded time).
# One target per input parser, seeded from fuzz/corpus/<name>/ (fuzz_<name>); add one with
# add_fuzzer(fuzz_NAME SOURCES... LIBS ...).
function(add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
  target_link_libraries(${name} PRIVATE ${F_LIBS} bodhi_warnings)
endfunction()

add_fuzzer(fuzz_gltf SOURCES gltf_fuzz.cpp LIBS bodhi_scene)
add_fuzzer(fuzz_frame_desc SOURCES frame_desc.cpp LIBS bodhi_protocol)
add_fuzzer(fuzz_ws_message SOURCES ws_message.cpp LIBS bodhi_server bodhi_protocol Threads::Threads)
add_fuzzer(fuzz_http SOURCES http.cpp LIBS bodhi_server bodhi_protocol Threads::Threads)
add_fuzzer(fuzz_jpeg SOURCES jpeg.cpp LIBS bodhi_codec)
add_fuzzer(fuzz_png SOURCES png.cpp LIBS bodhi_codec)
add_fuzzer(fuzz_exr SOURCES exr.cpp LIBS bodhi_codec)
