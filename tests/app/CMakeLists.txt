# The `bodhi` command line (app/): flags, help, version, exit codes. Renders nothing.
add_test(NAME app_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:bodhi>
  ${PROJECT_VERSION})
set_tests_properties(app_cli PROPERTIES TIMEOUT 60)
