# Server tests: protocol parsing (with a fuzz-style test), REST and WebSocket over loopback with
# real clients (httplib::Client, a Beast WebSocket client) against a FakeRenderer. No GPU.
set(BODHI_SERVER_TEST_LIBS
  bodhi_commands bodhi_server bodhi_protocol bodhi_codec bodhi_video bodhi_jpeg_stream PkgConfig::HTTPLIB Boost::headers Threads::Threads
  bodhi_warnings GTest::gtest_main)

add_executable(bodhi_server_tests AutoQualityServeTest.cpp ConnectionLimitsTest.cpp EncodePoolTest.cpp
  EncoderLoadTest.cpp
  FrameCacheTest.cpp FrameJobTest.cpp FrameLimitsTest.cpp FrameMetaTest.cpp FramePathTest.cpp
  InputLimiterTest.cpp JobQueueTest.cpp LinkAdapterTest.cpp RenderCostTest.cpp RestTest.cpp
  SceneApiTest.cpp SecurityTest.cpp SessionSchedulerTest.cpp SocketHelpersTest.cpp StampedStreamTest.cpp
  StreamTest.cpp
  VideoStreamTest.cpp WriteQueueTest.cpp)
target_link_libraries(bodhi_server_tests PRIVATE ${BODHI_SERVER_TEST_LIBS})
target_compile_definitions(bodhi_server_tests PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
gtest_discover_tests(bodhi_server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# Frame-rate comparisons: run alone (RUN_SERIAL) so a parallel ctest cannot skew them.
add_executable(bodhi_server_timing_tests BackPressureTest.cpp FairnessTest.cpp
  ConnectionFloodTest.cpp RenderQueueTest.cpp)
target_link_libraries(bodhi_server_timing_tests PRIVATE ${BODHI_SERVER_TEST_LIBS})
target_compile_definitions(bodhi_server_timing_tests PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
gtest_discover_tests(bodhi_server_timing_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 60 RUN_SERIAL TRUE LABELS timing)

# SIGTERM drain of a real serve process (bodhi_fake_serve, from tests/loadtest).
add_test(NAME server_sigterm_drain
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/drain_test.py $<TARGET_FILE:bodhi_fake_serve>)
set_tests_properties(server_sigterm_drain PROPERTIES TIMEOUT 60)

# Render time and memory on the real renderer (llvmpipe in CI): --max-render-ms refuses a frame
# predicted over it (2048x2048 with a 64x64 shadow map), the prediction follows what
# frames took, and RSS returns after a 640x640 frame. ~15 s.
add_test(NAME server_render_budget_and_memory
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/render_budget_test.py $<TARGET_FILE:bodhi>)
set_tests_properties(server_render_budget_and_memory PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)

# The short soak (tools/soak.py; the 10-minute one is in docs/security.md): 64 clients mixing
# streams, REST renders, joins, resizes and abrupt disconnects; errors, leaked fds, sessions left.
# 25 s on a loaded 2-core machine is still allocator warm-up (RSS doubled once with load 12, grew
# 0.45 % with less), so here RSS only catches gross leaks; the 10-minute run holds it to 5 %.
add_test(NAME server_soak_short
  COMMAND python3 ${CMAKE_SOURCE_DIR}/tools/soak.py
    --serve "$<TARGET_FILE:bodhi_fake_serve> serve" --clients 64 --duration 25
    --warmup-fraction 0.5 --max-rss-growth 1.0)
set_tests_properties(server_soak_short PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)

# The same mix on the real renderer (llvmpipe in CI) with small frames (--desc small), 30 s:
# RSS once the clients left within 5 % of its floor after the first third, 0 descriptors left,
# 0 unexpected answers, 0 sessions left. The 10-minute run: docs/security.md.
add_test(NAME server_soak_real_renderer
  COMMAND python3 ${CMAKE_SOURCE_DIR}/tools/soak.py
    --serve "$<TARGET_FILE:bodhi> serve" --desc small --clients 64 --duration 30)
set_tests_properties(server_soak_real_renderer PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)

# Operations (tests/server/ops_test.py, Debian's python3 for python3-yaml and python3-jsonschema):
# the OpenAPI lint, live answers against the spec, promtool on /metrics and the Grafana
# dashboard's queries, the JSON access log. A few seconds in all.
find_program(BODHI_PROMTOOL promtool)
set(BODHI_OPS_TEST /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/ops_test.py)
add_test(NAME openapi_lint_is_clean COMMAND ${BODHI_OPS_TEST} lint)
add_test(NAME openapi_live_answers_match_the_spec
  COMMAND ${BODHI_OPS_TEST} openapi $<TARGET_FILE:bodhi_fake_serve>)
add_test(NAME metrics_pass_promtool_and_feed_the_dashboard
  COMMAND ${BODHI_OPS_TEST} metrics $<TARGET_FILE:bodhi_fake_serve> ${BODHI_PROMTOOL})
add_test(NAME logs_json_access_lines_without_secrets
  COMMAND ${BODHI_OPS_TEST} logs $<TARGET_FILE:bodhi_fake_serve>)
set_tests_properties(openapi_lint_is_clean openapi_live_answers_match_the_spec
  metrics_pass_promtool_and_feed_the_dashboard logs_json_access_lines_without_secrets
  PROPERTIES TIMEOUT 90)

# A slow link, for real (tests/server/slow_link_test.py): the real renderer and a client in a
# private network namespace whose loopback tc's token bucket limits; H.264 keeps its frame rate,
# JPEG adapts. Needs root and unshare -n (CI has both); elsewhere it reports itself skipped (77).
# A failed run is tried again in a fresh namespace, up to three attempts (slow_link_test.py
# --attempts): on the busy 2-core machine the Python client itself reads slowly enough that the
# unthrottled JPEG session adapts too, and then there is nothing left to compare.
add_test(NAME server_slow_link_video_keeps_its_rate_and_jpeg_adapts
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/slow_link_test.py $<TARGET_FILE:bodhi>)
set_tests_properties(server_slow_link_video_keeps_its_rate_and_jpeg_adapts PROPERTIES
  TIMEOUT 240 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
