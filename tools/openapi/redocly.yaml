# `redocly lint` of protocol/openapi.yaml: Redocly's recommended rules, every one an error here
# (the test fails on warnings too), with these exceptions, each for a reason:
extends:
  - recommended
rules:
  # The project has no licence file yet: naming one in the spec is not this file's call.
  info-license: off
  # The WebSocket upgrade succeeds with 101 Switching Protocols; HTTP has no 2xx for it.
  operation-2xx-response:
    severity: error
  # MethodNotAllowed is what any path answers for a method it does not list; OpenAPI has no
  # place for "every other method", so it is documented as a component (tests/server check it).
  no-unused-components:
    severity: error
