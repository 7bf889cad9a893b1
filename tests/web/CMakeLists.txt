# Browser test of web-client/ against a real `bodhi serve` (Debian's chromium + playwright-core from
# web-client's npm packages; tools/setup.sh installs both). The screenshot and the screenshots of the
# states checked (e2e-artefacts/) go to the build tree;
# docs/images/client.png is refreshed by running the script by hand.
add_test(NAME web_client_e2e
         COMMAND node ${CMAKE_SOURCE_DIR}/tests/web/e2e.mjs $<TARGET_FILE:bodhi>)
set_tests_properties(web_client_e2e PROPERTIES
  TIMEOUT 180
  RUN_SERIAL TRUE
  ENVIRONMENT "BODHI_SCREENSHOT=${CMAKE_CURRENT_BINARY_DIR}/client.png;BODHI_E2E_ARTEFACTS=${CMAKE_CURRENT_BINARY_DIR}/e2e-artefacts")

# The client's pure modules (header parsing, frame assembly, camera, adaptive rule): no browser.
add_test(NAME web_client_unit COMMAND node --test ${CMAKE_SOURCE_DIR}/tests/web/unit.mjs)
set_tests_properties(web_client_unit PROPERTIES TIMEOUT 30)
