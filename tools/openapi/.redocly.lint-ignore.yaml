# Problems the lint of protocol/openapi.yaml ignores, each explained in redocly.yaml beside it
# (the WebSocket upgrade answers 101; MethodNotAllowed applies to methods a path does not list).
../../protocol/openapi.yaml:
  operation-2xx-response:
    - '#/paths/~1api~1v1~1stream/get/responses'
  no-unused-components:
    - '#/components/responses/MethodNotAllowed'
