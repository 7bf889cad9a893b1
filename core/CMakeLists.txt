# core: the domain types and policies every layer shares: FrameDesc / FrameImage, the stages,
# the knob table and validation, the FrameRenderer seam, the scene limits, the quality=auto rule,
# where the data files live and the build's version. Links nothing: no GL, no HTTP, no JSON (the
# wire forms are in protocol/); it names one enum of codec/JpegStream.h (the JPEG chroma
# sampling), header only.
add_library(bodhi_core STATIC AutoQualityTable.cpp Knobs.cpp Paths.cpp SceneLimits.cpp Validate.cpp)
target_include_directories(bodhi_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bodhi_core PRIVATE bodhi_warnings)
# quality=auto's table when no --auto-quality is given (written by `bodhi quality`).
target_compile_definitions(bodhi_core PRIVATE
  BODHI_DEFAULT_AUTO_QUALITY="${CMAKE_SOURCE_DIR}/accuracy/auto_default.json")
# The version of project(), for `bodhi --version` and GET /api/v1/info. A fact of the build, like
# the data folder (Paths.h): here, beside the other facts both the CLI and the server read.
configure_file(Version.h.in ${CMAKE_BINARY_DIR}/generated/core/Version.h @ONLY)
target_include_directories(bodhi_core PUBLIC ${CMAKE_BINARY_DIR}/generated)
