cmake_minimum_required(VERSION 3.22)
project(bodhi VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(BODHI_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(BODHI_BUILD_TESTS "Build the test suite" ON)
option(BODHI_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(BODHI_FUZZ "Build the libFuzzer targets in fuzz/ (clang; implies ASan + UBSan)" OFF)
set(BODHI_ASSET_DIR "${CMAKE_SOURCE_DIR}/build-assets" CACHE PATH
    "Where tools/setup.sh put the default scene and skies (overridable at run time by BODHI_ASSETS)")

add_library(bodhi_warnings INTERFACE)
target_compile_options(bodhi_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
$<$<BOOL:${BODHI_WERROR}>:-Werror>)

if(BODHI_SANITIZE OR BODHI_FUZZ)
  # Any UB report fails the run instead of printing and carrying on. Fuzzers always get both:
  # every library they link is instrumented too, so an overrun inside them is caught.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(BODHI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BODHI_FUZZ needs clang (tools/fuzz.sh sets CC/CXX to clang)")
  endif()
  # Coverage for libFuzzer in every library the fuzzers link; the runtime only in fuzz_* targets.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glm REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(libjpeg-turbo REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Boost 1.74 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(spdlog REQUIRED)

include(cmake/EmbedShaders.cmake)

add_subdirectory(core)
add_subdirectory(protocol)
add_subdirectory(codec)
add_subdirectory(renderer)
add_subdirectory(accuracy)
add_subdirectory(server)
add_subdirectory(loadtest)
add_subdirectory(tools)
add_subdirectory(app)
if(BODHI_FUZZ)
  add_subdirectory(fuzz)
endif()

include(cmake/Package.cmake)

if(BODHI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
