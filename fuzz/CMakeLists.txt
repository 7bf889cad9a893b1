# libFuzzer targets (clang only, with ASan + UBSan): configured by -DBODHI_FUZZ=ON, built and run
# for a bounded time by tools/fuzz.sh (and the ctest entries that call it). One target per input
# parser; add more with add_fuzzer(NAME SOURCES... LIBS ...).
function(add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
endfunction()

add_fuzzer(fuzz_gltf SOURCES gltf_fuzz.cpp LIBS bodhi_scene)
