# Tests: one executable per area, all registered with ctest. GL tests run on whatever EGL device
# the machine has (llvmpipe here and in CI) at small sizes.
include(GoogleTest)
add_subdirectory(unit)
add_subdirectory(renderer)
add_subdirectory(accuracy)
add_subdirectory(server)
add_subdirectory(loadtest)
add_subdirectory(web)
