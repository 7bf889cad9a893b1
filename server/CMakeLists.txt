# server: `bodhi serve`. Boost.Beast owns the port (HTTP + WebSocket); REST routes are plain
# functions over transport-neutral Request/Response (Api.cpp). Never includes GL or renderer/.
add_library(bodhi_server STATIC
  Access.cpp
  Api.cpp
  ConnectionTracker.cpp
  EncodePool.cpp
  EncoderLoad.cpp
  FrameEncoder.cpp
  FrameJob.cpp
  FrameLimits.cpp
  FrameMeta.cpp
  FrameStamp.cpp
  Http.cpp
  HttpConnection.cpp
  InputLimiter.cpp
  JobQueue.cpp
  LinkAdapter.cpp
  Listener.cpp
  Log.cpp
  MemoryTrim.cpp
  Metrics.cpp
  Refusal.cpp
  RenderCost.cpp
  RenderService.cpp
  RenderServiceFrames.cpp
  RenderServiceSessions.cpp
  Serve.cpp
  ServerConfig.cpp
  Session.cpp
  SocketHelpers.cpp
  StampedStream.cpp
  TcpInfo.cpp
  VideoStream.cpp
  WriteQueue.cpp
  WsConnection.cpp)
target_include_directories(bodhi_server PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(bodhi_server PRIVATE
  BODHI_VERSION="${PROJECT_VERSION}"
  BODHI_DEFAULT_WEB_ROOT="${CMAKE_SOURCE_DIR}/web-client/dist"
  BOOST_BEAST_USE_STD_STRING_VIEW)
target_link_libraries(bodhi_server
  PUBLIC bodhi_protocol
  PRIVATE bodhi_codec bodhi_video spdlog::spdlog Boost::headers Threads::Threads bodhi_warnings)
# The OpenAPI spec, served at /api/v1/openapi.yaml: embedded, so the binary serves its own.
bodhi_embed_shaders(TARGET bodhi_server NAMESPACE bodhi::server::embedded
  SOURCES ${CMAKE_SOURCE_DIR}/protocol/openapi.yaml)
