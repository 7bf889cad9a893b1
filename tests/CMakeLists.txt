# Tests: one executable per area, all registered with ctest. GL tests run on whatever EGL device
# the machine has (llvmpipe here and in CI) at small sizes.
include(GoogleTest)
add_subdirectory(codec)
add_subdirectory(core)
add_subdirectory(protocol)
add_subdirectory(app)
add_subdirectory(renderer)
add_subdirectory(accuracy)
add_subdirectory(server)
add_subdirectory(loadtest)
add_subdirectory(web)
add_subdirectory(clients)

# Packaging and deployment files: the .deb installed into a scratch root and run from there
# (tests/package_test.sh; packs the built tree, never rebuilds), the Kubernetes manifest against
# a schema of its fields (tests/deploy_check.py).
add_test(NAME package_installs_and_runs_from_its_prefix
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/package_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(package_installs_and_runs_from_its_prefix PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
add_test(NAME kubernetes_manifest_matches_its_schema
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/deploy_check.py)
set_tests_properties(kubernetes_manifest_matches_its_schema PROPERTIES TIMEOUT 30)

# The layering rules (tests/layers_check.sh): raw GL only in renderer/gl/, no GL in the server,
# core, protocol or load tester, no HTTP in the renderer, core or protocol, no JSON in the core; no
# issue numbers in source comments, no function over 80 lines but the listed ones.
add_test(NAME layers_gl_calls_stay_in_renderer_gl COMMAND bash ${CMAKE_SOURCE_DIR}/tests/layers_check.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(layers_gl_calls_stay_in_renderer_gl PROPERTIES TIMEOUT 30)
