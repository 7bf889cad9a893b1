# loadtest tests. bodhi_loadtest_tests: the command against an in-process FakeRenderer server.
# loadtest_real_renderer: one short run against `bodhi serve` on whatever GL device there is.
# deploy_nginx: two bodhi_fake_serve backends behind nginx from deploy/run-local.sh (skipped when
# nginx is not installed; tools/setup.sh installs nginx-light).
add_executable(bodhi_loadtest_tests LoadtestTest.cpp)
target_link_libraries(bodhi_loadtest_tests PRIVATE bodhi_loadtest_command bodhi_loadtest bodhi_server bodhi_protocol
  bodhi_codec PkgConfig::HTTPLIB Boost::headers Threads::Threads bodhi_warnings GTest::gtest_main)
gtest_discover_tests(bodhi_loadtest_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

add_executable(bodhi_fake_serve FakeServe.cpp)
target_link_libraries(bodhi_fake_serve PRIVATE bodhi_commands bodhi_server bodhi_protocol bodhi_codec Threads::Threads
  bodhi_warnings)

add_test(NAME loadtest_real_renderer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/real_renderer_test.sh $<TARGET_FILE:bodhi>)
set_tests_properties(loadtest_real_renderer PROPERTIES TIMEOUT 90 RUN_SERIAL TRUE)

add_test(NAME deploy_nginx
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/nginx_test.py
    --bodhi $<TARGET_FILE:bodhi> --fake-serve $<TARGET_FILE:bodhi_fake_serve>
    --run-local ${CMAKE_SOURCE_DIR}/deploy/run-local.sh)
set_tests_properties(deploy_nginx PROPERTIES TIMEOUT 90 SKIP_RETURN_CODE 77)
