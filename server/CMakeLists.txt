# server: REST (cpp-httplib) + WebSocket (Boost.Beast). Never includes GL.
