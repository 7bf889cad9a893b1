# libFuzzer targets (clang only: configure with -DBODHI_FUZZ=ON, see tools/fuzz.sh). Each target is
# fuzz/<name>.cpp with a seed corpus in fuzz/corpus/<name>/; tools/fuzz.sh runs every fuzz_*
# binary it finds for a bounded time. Add a target with one add_fuzzer() line.
function(add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} ${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS} bodhi_warnings)
endfunction()

add_fuzzer(frame_desc LIBS bodhi_protocol)
add_fuzzer(ws_message LIBS bodhi_server bodhi_protocol Threads::Threads)
add_fuzzer(http LIBS bodhi_server bodhi_protocol Threads::Threads)
add_fuzzer(jpeg LIBS bodhi_codec)
add_fuzzer(png LIBS bodhi_codec)
add_fuzzer(exr LIBS bodhi_codec)
