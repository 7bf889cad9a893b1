openapi: 3.0.3
info:
  title: Bodhi render server
  version: 0.1.0
  description: >
    Headless GPU remote rendering. REST under /api/v1; frames stream over the WebSocket at
    /api/v1/stream (see PROTOCOL.md for its messages and the binary frame header). Field ranges
    are documented in PROTOCOL.md and enforced by protocol/Json.cpp.
    A server started with --token-file wants a bearer token on every /api/v1 route except
    /api/v1/health (public unless --public-health 0); /metrics needs one unless --public-metrics 1;
    the web client's static files are public. Without --token-file the server listens on loopback
    only and no token is asked. Every request is also checked for its Host (on loopback) and,
    when state-changing or a WebSocket upgrade, for its Origin (403).
    A method a path does not have is answered 405 with an `Allow` header listing the ones it has
    (the MethodNotAllowed response); an unexpected failure is 500 internal, in the same error
    shape. The running server serves this file at /api/v1/openapi.yaml.
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []
paths:
  /api/v1/render:
    post:
      operationId: render
      summary: Render one frame (stateless)
      requestBody:
        required: false
        content:
          application/json:
            schema: {$ref: '#/components/schemas/FrameDesc'}
            example: {width: 640, height: 360, stage: final, camera: {eye: [2, 1.2, 2.5], fov_deg: 40}}
      parameters:
        - {name: If-None-Match, in: header, required: false, schema: {type: string}}
      responses:
        '200':
          description: The image of the one asked stage
          headers:
            ETag: {schema: {type: string}, description: quoted 16-hex-digit desc hash}
            X-Bodhi-Gpu-Ms: {schema: {type: string}, description: 'per pass in execution order (docs/pipeline.md), e.g. gbuffer=0.412,shadow_moments=0.950,sky_visibility=2.100,shadow=0.120,sky_occlusion=0.075,sky_occlusion_up=0.030,diffuse=0.060,specular=0.080,reflection=0.070,light_cull=0.030,composite=0.150,post_grade=0.050,final=0.060'}
            X-Bodhi-Gpu-Total-Ms: {schema: {type: string}}
            X-Bodhi-Readback-Ms: {schema: {type: string}}
            X-Bodhi-Render-Ms: {schema: {type: string}}
            X-Bodhi-Encode-Ms: {schema: {type: string}}
            X-Bodhi-Predicted-Ms: {schema: {type: string}, description: 'what the cost model predicted this render and its encode would take on this device, before it ran (--max-render-ms)'}
            X-Bodhi-Encoder: {schema: {type: string, enum: [gpu_jpeg, turbojpeg, png, exr]}, description: 'what encoded this image'}
            X-Bodhi-Frame-Latency-Ms: {schema: {type: string}, description: 'submit to frame back on the CPU (GPU work and transfer)'}
            X-Bodhi-Frame-Id: {schema: {type: string}}
            X-Bodhi-Stage: {schema: {type: string}}
            X-Bodhi-Cache: {schema: {type: string, enum: [hit, miss]}}
            X-Bodhi-Quality: {schema: {type: string, enum: [auto, request]}, description: 'auto: the knobs came from the quality=auto table'}
            X-Bodhi-Quality-Settings: {schema: {type: string}, description: 'the knobs rendered with, e.g. shadow_map_size=2048,poisson_taps=4,bleed_reduction=0.3,shadow_filter=vsm,evsm_exponent=40,ssao_samples=4,ssao_radius=0.35,ssao_blur_taps=0,ssao_method=gtao,sky_occlusion_directions=64,sky_occlusion_size=128,sky_occlusion_scale=2,supersample=1,jpeg_quality=85'}
            X-Bodhi-Quality-Note: {schema: {type: string}, description: 'quality=auto only, when the scene has no table entry of its own: says the default scene''s was used'}
            X-Bodhi-Quality-Measured-Size: {schema: {type: string}, description: 'quality=auto only: the frame size (WxH) the applied table entry was measured at, the nearest to this frame''s in pixel count'}
          content:
            image/jpeg: {schema: {type: string, format: binary}}
            image/png: {schema: {type: string, format: binary}}
            image/x-exr: {schema: {type: string, format: binary}}
        '304': {description: The ETag matched If-None-Match}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/Error'}
        '413': {description: 'too_large (size, body) or too_costly (predicted milliseconds over --max-render-ms; the message gives the prediction and the budget)', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '422': {description: 'scene_refused: the scene''s file was refused by the loader (the message says why)', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '431': {description: header_too_large, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '500': {description: 'render_failed / encode_failed (this request only), or internal', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '503': {$ref: '#/components/responses/Busy'}
      description: >
        "quality": "auto" renders with the knobs and JPEG quality `bodhi quality` chose for the
        scene (the server's --auto-quality table); 400 (field quality) when the table has no entry
        for the scene, 503 auto_quality_unavailable when no table is loaded.
  /api/v1/schema:
    get:
      operationId: getSchema
      summary: The FrameDesc fields and quality knobs as JSON (names, types, ranges, defaults)
      description: Generated from the knob table (core/Knobs.h), the same one the server validates with.
      responses:
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '200':
          description: the schema
          content:
            application/json:
              schema: {type: object}
  /api/v1/stages:
    get:
      operationId: listStages
      summary: The ten buffer stages in pipeline order
      responses:
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '200':
          description: stages
          content:
            application/json:
              schema:
                type: object
                properties:
                  stages:
                    type: array
                    items:
                      type: object
                      properties:
                        index: {type: integer}
                        name: {$ref: '#/components/schemas/StageName'}
                        description: {type: string}
  /api/v1/scenes:
    get:
      operationId: listScenes
      summary: Scenes and skies the renderer knows
      responses:
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '200':
          description: names
          content:
            application/json:
              schema:
                type: object
                properties:
                  scenes: {type: array, items: {type: string}}
                  skies: {type: array, items: {type: string}}
                  loaded: {type: string}
                  details:
                    type: array
                    description: every scene (--scene, --scenes DIR) with what the loader found
                    items:
                      type: object
                      properties:
                        name: {type: string}
                        state: {type: string, enum: [loading, ready, refused]}
                        triangles: {type: integer, description: when ready}
                        bounds:
                          type: object
                          description: of every drawn instance, scene units (when ready)
                          properties:
                            min: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
                            max: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
                        bytes: {type: integer, description: memory of the parsed scene}
                        error: {type: string, description: the loader's refusal}
  /api/v1/info:
    get:
      operationId: getInfo
      summary: Version, GL renderer, device and limits
      responses:
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '200':
          description: info
          content:
            application/json:
              schema:
                type: object
                properties:
                  name: {type: string}
                  version: {type: string}
                  protocol_version: {type: integer}
                  gl_renderer: {type: string}
                  gl_vendor: {type: string}
                  gl_version: {type: string}
                  device: {type: string}
                  raster_auto: {type: string, description: 'what quality.raster=auto picks on this device (compute or hardware)'}
                  gpu: {type: integer}
                  scene: {type: string}
                  http_port: {type: integer}
                  ws_port: {type: integer}
                  ws_path: {type: string}
                  limits:
                    type: object
                    properties:
                      max_image_side: {type: integer}
                      max_sessions: {type: integer}
                      max_body_bytes: {type: integer}
                      max_point_lights: {type: integer}
                      max_stream_fps: {type: number}
                      max_render_queue: {type: integer}
                      max_render_ms: {type: number, description: 'milliseconds one frame may take on this device, render and encode, as the cost model predicts it (--max-render-ms)'}
                      max_connections: {type: integer}
                      max_connections_per_client: {type: integer}
                      header_timeout_s: {type: number}
                      idle_timeout_s: {type: number}
                      max_input_rate: {type: integer, description: WebSocket messages per second per socket}
                      max_sessions_per_token: {type: integer}
                      max_bytes_in_flight: {type: integer}
                      drain_seconds: {type: number}
                  auth:
                    type: object
                    properties:
                      required: {type: boolean}
                      scheme: {type: string, enum: [bearer, none]}
                      ws_subprotocol: {type: string, example: bodhi}
                      ws_bearer_prefix: {type: string, example: bodhi.bearer.}
                  scene_limits:
                    type: object
                    description: what a scene file may cost (PROTOCOL.md, flags --max-*)
                    properties:
                      max_file_bytes: {type: integer}
                      max_triangles: {type: integer}
                      max_node_instances: {type: integer}
                      max_image_pixels: {type: integer}
                      max_texture_pixels: {type: integer}
                  auto_quality:
                    type: object
                    description: the quality=auto table (--auto-quality)
                    properties:
                      loaded: {type: boolean}
                      source: {type: string}
                      scenes: {type: array, items: {type: string}}
                      sizes: {type: object, additionalProperties: {type: array, items: {type: string}}, description: 'per scene, the frame sizes (WxH) its entries were measured at; quality=auto takes the nearest in pixel count'}
                      error: {type: string, description: why it is not loaded; empty when loaded}
                  encoder:
                    type: object
                    description: which encoder makes the frames (--encoder auto|cpu)
                    properties:
                      jpeg: {type: string, enum: [gpu_jpeg, turbojpeg], description: encoder of JPEG frames' final stage}
                      gpu_jpeg_available: {type: boolean}
                      gpu_jpeg_note: {type: string, description: why the GPU encoder is or is not there}
                      last_frame: {type: string, enum: [gpu_jpeg, turbojpeg, png, exr, libx264, h264_nvenc], description: encoder of the last stage encoded}
                      stages_encoded: {type: object, additionalProperties: {type: integer}, description: 'stage images encoded, by encoder'}
                      cpu_threads: {type: integer, description: CPU encode threads}
                      video:
                        type: object
                        description: the H.264 encoder new video sessions get (NVENC is found by opening a session)
                        properties:
                          h264: {type: string, nullable: true, description: 'libx264 or h264_nvenc; null: no H.264 encoder here'}
                          hardware: {type: boolean}
                          note: {type: string}
                          allowed_hardware: {type: boolean, description: '--video-encoder auto'}
                          preset: {type: string, description: libx264 speed preset}
                          threads: {type: integer, description: libx264 slice threads a stream}
                          crf: {type: integer, description: libx264 constant quality under the session's bitrate cap}
  /api/v1/health:
    get:
      operationId: getHealth
      summary: Liveness of the render thread
      security: [{}, {bearer: []}]
      description: Public unless --public-health 0. Answered even over the connection limits.
      responses:
        '200': {description: ok, content: {application/json: {schema: {$ref: '#/components/schemas/Health'}}}}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {description: 'status "draining" (SIGTERM received) or "down" (no render thread)', content: {application/json: {schema: {$ref: '#/components/schemas/Health'}}}}
  /api/v1/openapi.yaml:
    get:
      operationId: getOpenApi
      summary: This document, as built into the server
      security: [{}]
      responses:
        '200': {description: the OpenAPI description, content: {application/yaml: {schema: {type: string}}}}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
  /metrics:
    get:
      operationId: getMetrics
      summary: Prometheus text exposition
      description: >
        Needs the token unless --public-metrics 1. Names, units and labels: docs/operations.md.
      responses:
        '200': {description: metrics, content: {text/plain: {schema: {type: string}}}}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
  /api/v1/sessions:
    get:
      operationId: listSessions
      summary: List the caller's sessions
      responses:
        '200':
          description: sessions
          content:
            application/json:
              schema: {type: object, properties: {sessions: {type: array, items: {$ref: '#/components/schemas/Session'}}}}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
    post:
      operationId: createSession
      summary: Create a session (watch it at /api/v1/stream?session=ID)
      requestBody:
        required: false
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                desc: {$ref: '#/components/schemas/FrameDesc'}
                fps: {type: number, minimum: 0, maximum: 240}
                refine_ms: {type: number, minimum: 0, maximum: 10000, description: 'still refinement, with fps 0: once the view has rested this many ms after its frame, that frame is sent once more supersampled 2x2 as JPEG 95 4:4:4; 0 (default) off'}
                bitrate_kbps: {type: number, minimum: 0, maximum: 200000, description: 'video (format h264): the bitrate asked for, kbit/s, 0 (default) = 14000 at 1920x1080, scaled by (pixels / 1920x1080)^0.6; else at least 100'}
                adapt: {type: boolean, default: true, description: 'link adaptation: lower the bitrate (video) or the JPEG quality and scale while the socket drains slower than the frames come'}
      responses:
        '201':
          description: created
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: '#/components/schemas/Session'}}}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '404': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '422': {$ref: '#/components/responses/Error'}
        '429': {$ref: '#/components/responses/Busy'}
        '503': {$ref: '#/components/responses/Busy'}
  /api/v1/sessions/{id}:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string}}
    get:
      operationId: getSession
      summary: One session's state
      responses:
        '200': {description: session, content: {application/json: {schema: {$ref: '#/components/schemas/Session'}}}}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '404': {$ref: '#/components/responses/Error'}
    patch:
      operationId: updateSession
      summary: Latest wins; partial desc merged all-or-nothing
      requestBody:
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                desc: {$ref: '#/components/schemas/FrameDesc'}
                fps: {type: number, minimum: 0, maximum: 240}
                refine_ms: {type: number, minimum: 0, maximum: 10000, description: 'still refinement, with fps 0: once the view has rested this many ms after its frame, that frame is sent once more supersampled 2x2 as JPEG 95 4:4:4; 0 (default) off'}
                bitrate_kbps: {type: number, minimum: 0, maximum: 200000, description: 'video (format h264): the bitrate asked for, kbit/s, 0 (default) = 14000 at 1920x1080, scaled by (pixels / 1920x1080)^0.6; else at least 100'}
                adapt: {type: boolean, default: true, description: 'link adaptation: lower the bitrate (video) or the JPEG quality and scale while the socket drains slower than the frames come'}
                seq: {type: integer, minimum: 0}
      responses:
        '200': {description: updated, content: {application/json: {schema: {$ref: '#/components/schemas/Session'}}}}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '404': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '422': {$ref: '#/components/responses/Error'}
    delete:
      operationId: deleteSession
      summary: End a session
      responses:
        '204': {description: 'deleted; watching sockets get session_ended'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '500': {$ref: '#/components/responses/Internal'}
        '404': {$ref: '#/components/responses/Error'}
  /api/v1/stream:
    get:
      operationId: openStream
      summary: WebSocket upgrade (see PROTOCOL.md)
      description: >
        Browsers pass the token as a second subprotocol, `Sec-WebSocket-Protocol: bodhi,
        bodhi.bearer.<token>`; the server answers `bodhi` (never the token). Other clients may send
        `Authorization: Bearer <token>`. Another token's session is 404.
      parameters:
        - {name: session, in: query, required: false, schema: {type: string}}
        - {name: Sec-WebSocket-Protocol, in: header, required: false, schema: {type: string}}
      responses:
        '101': {description: Switching Protocols}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/Error'}
        '426':
          description: upgrade_required (a plain GET, not a WebSocket upgrade)
          headers: {Upgrade: {schema: {type: string, enum: [websocket]}}}
          content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
        '500': {$ref: '#/components/responses/Internal'}
        '429': {$ref: '#/components/responses/Busy'}
        '503': {$ref: '#/components/responses/Busy'}
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: One of the tokens in the server's --token-file (BODHI_TOKEN_FILE).
  responses:
    Unauthorized:
      description: unauthorized (no token, or not one of the server's)
      headers: {WWW-Authenticate: {schema: {type: string, example: Bearer realm="bodhi"}}}
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
    Forbidden:
      description: forbidden_origin (Origin neither the page's own nor --allow-origin) or forbidden_host (Host not a name of this loopback server)
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
    Error:
      description: '{"error":{"code","message","field"}}'
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
    MethodNotAllowed:
      description: method_not_allowed (a method the path does not have)
      headers: {Allow: {required: true, schema: {type: string, example: 'GET, PATCH, DELETE'}}}
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
    Internal:
      description: internal (an unexpected failure; the message says what)
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
    Busy:
      description: "Over a limit, retry later: busy, too_many_sessions (503 server-wide, 429 per token), too_many_connections, shutting_down"
      headers: {Retry-After: {schema: {type: integer}}}
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
  schemas:
    Health:
      type: object
      required: [status]
      properties:
        status: {type: string, enum: [ok, draining, down]}
    Error:
      type: object
      properties:
        error:
          type: object
          required: [code, message, field]
          properties:
            code: {type: string}
            message: {type: string}
            field: {type: string, description: 'JSON path, e.g. camera.fov_deg; empty for the whole document'}
    StageName:
      type: string
      enum: [depth, normals, shadow_moments, shadow, diffuse, specular, reflection, composite, ssao, final]
    Vec3: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
    FrameDesc:
      type: object
      additionalProperties: false
      description: '`stage` and `stages` are two spellings of one field: a desc may use one, not both.'
      not: {required: [stage, stages], properties: {stage: {}, stages: {}}}
      properties:
        width: {type: integer, minimum: 16, maximum: 8192, default: 1280}
        height: {type: integer, minimum: 16, maximum: 8192, default: 720}
        stage: {$ref: '#/components/schemas/StageName'}
        stages: {type: array, items: {$ref: '#/components/schemas/StageName'}, minItems: 1, maxItems: 10, uniqueItems: true, default: [final]}
        scene: {type: string, pattern: '^[A-Za-z0-9_.-]{1,128}$', default: default}
        sky: {type: string, pattern: '^[A-Za-z0-9_.-]{1,128}$', default: default}
        camera:
          type: object
          nullable: true
          additionalProperties: false
          properties:
            eye: {$ref: '#/components/schemas/Vec3'}
            target: {$ref: '#/components/schemas/Vec3'}
            up: {$ref: '#/components/schemas/Vec3'}
            fov_deg: {type: number, exclusiveMinimum: true, minimum: 1, exclusiveMaximum: true, maximum: 170, default: 40}
            near: {type: number, exclusiveMinimum: true, minimum: 0, maximum: 1000000, default: 0.05}
            far: {type: number, exclusiveMinimum: true, minimum: 0, maximum: 1000000, default: 100}
        light:
          type: object
          additionalProperties: false
          properties:
            direction: {$ref: '#/components/schemas/Vec3'}
            color: {$ref: '#/components/schemas/Vec3'}
            intensity: {type: number, minimum: 0, maximum: 1000, default: 12}
        point_lights:
          type: object
          additionalProperties: false
          properties:
            count: {type: integer, minimum: 0, maximum: 4096, default: 12}
            intensity: {type: number, minimum: 0, maximum: 1000, default: 1.5}
            radius: {type: number, exclusiveMinimum: true, minimum: 0, maximum: 1000, default: 1.6}
        exposure: {type: number, exclusiveMinimum: true, minimum: 0, maximum: 1000, default: 0.42}
        quality:
          description: >
            The knobs, or the string "auto": the scene's choice from the server's quality=auto
            table, which also sets jpeg_quality (an object turns auto off again).
          oneOf:
            - {type: string, enum: [auto]}
            - {$ref: '#/components/schemas/Quality'}
        format: {type: string, enum: [jpeg, png, exr, h264], default: jpeg, description: 'h264: sessions only (POST /render refuses it); width and height even'}
        jpeg_quality: {type: integer, minimum: 1, maximum: 100, default: 85}
        jpeg_chroma: {type: string, enum: ['420', '444'], default: '420', description: 'JPEG chroma sampling: 420 halves Cb and Cr each way; 444 keeps them whole (sharper colour edges, about a fifth more bytes)'}
    Quality:
      type: object
      additionalProperties: false
      properties:
        # generated:quality begin (core/Knobs.h; tests/protocol/SchemaTest.cpp, BODHI_BLESS=1)
        shadow_map_size: {type: integer, minimum: 64, maximum: 8192, default: 4096, description: 'VSM resolution (square)'}
        poisson_taps: {type: integer, minimum: 1, maximum: 32, default: 12, description: 'Poisson filter taps on the VSM'}
        poisson_radius: {type: number, minimum: 0, maximum: 16, default: 1.5, description: 'Poisson kernel radius in shadow-map texels'}
        bleed_reduction: {type: number, minimum: 0, maximum: 0.99, default: 0.3, description: 'linstep amount against VSM light bleeding'}
        min_variance: {type: number, minimum: 0, maximum: 0.01, default: 2e-05, description: 'Chebyshev min-variance clamp'}
        shadow_filter: {type: string, enum: ['vsm', 'evsm'], default: 'vsm', description: 'sun shadow filter: variance (2 moments, RG32F) or exponential variance shadow maps (4 moments, RGBA32F)'}
        evsm_exponent: {type: number, minimum: 1, maximum: 42, default: 40, description: 'EVSM warp exponent (both warps); 42 is the most fp32 moments hold'}
        ssao_samples: {type: integer, minimum: 1, maximum: 64, default: 16, description: 'SSAO depth taps (GTAO: floor(n / 8) slices, at least 1)'}
        ssao_radius: {type: number, exclusiveMinimum: true, minimum: 0, maximum: 10, default: 0.35, description: 'SSAO radius in view units'}
        ssao_blur_taps: {type: integer, minimum: 0, maximum: 64, default: 16, description: 'depth-aware SSAO blur taps; 0 = no blur'}
        ssao_method: {type: string, enum: ['crytek', 'gtao'], default: 'gtao', description: 'screen-space AO method (the ssao stage; it darkens the final only where sky_occlusion is off)'}
        edge_blur: {type: boolean, default: true, description: 'Sobel-driven edge blur and isolated-pixel clamp in post'}
        parallax: {type: boolean, default: true, description: 'relief mapping from the height map'}
        parallax_fade: {type: boolean, default: false, description: 'fade relief mapping out where a pixel covers 1-4 height-map texels or more (less shimmer on distant ground, less relief)'}
        parallax_scale: {type: number, minimum: 0, maximum: 0.2, default: 0.04, description: 'height-map depth in UV units'}
        compute_passes: {type: boolean, default: true, description: 'screen-space passes as compute shaders (false: fragment shaders)'}
        raster: {type: string, enum: ['auto', 'compute', 'hardware'], default: 'auto', description: 'who rasterises the G-buffer and the shadow map (auto: compute where the GPU has 64-bit atomics, else the raster units)'}
        lod_pixels: {type: number, minimum: 0, maximum: 64, default: 0, description: 'level of detail: coarsest level whose triangles average at most this many pixels; 0 = full detail'}
        shadow_fit: {type: string, enum: ['scene', 'view'], default: 'scene', description: 'what the sun''s shadow map covers: the whole scene (reused while only the camera moves) or what the view sees receive shadow (sharper; redrawn when the view moves)'}
        sky_occlusion: {type: boolean, default: true, description: 'the sky''s light (diffuse and reflected) shadowed by the scene itself, through a depth map seen from each of sky_occlusion_directions directions'}
        sky_occlusion_directions: {type: integer, minimum: 4, maximum: 64, default: 64, description: 'directions the sky''s light is split into for sky occlusion (one depth map each)'}
        sky_occlusion_size: {type: integer, minimum: 32, maximum: 2048, default: 512, description: 'side of each sky-occlusion depth map in texels (over the scene''s bounding sphere)'}
        sky_occlusion_scale: {type: integer, minimum: 1, maximum: 4, default: 2, description: 'sky occlusion is traced at one pixel in N x N and upsampled by depth and normal (1: every pixel)'}
        supersample: {type: integer, minimum: 1, maximum: 4, default: 1, description: 'samples a pixel along each axis: rendered at N x the size, box-filtered down in the final pass (N² the cost; every stage is returned at the asked size; width and height x N at most the largest image side)'}
        temporal: {type: string, enum: ['off', 'taa', 'auto'], default: 'auto', description: 'temporal accumulation: sub-pixel jitter resolved against the session''s reprojected history (taa; a frame without history starts one); auto: taa for a session''s video frames, off for any other'}
        render_scale: {type: number, minimum: 0.5, maximum: 1, default: 1, description: 'with temporal taa: the passes before the resolve run at this fraction of the size and the resolve writes the asked size (temporal upscaling; ignored without taa)'}
        temporal_sharpen: {type: number, minimum: 0, maximum: 1, default: 0, description: 'with temporal taa: sharpening of the resolved frame (an unsharp mask kept within the range of the pixel''s 4 neighbours; 0 off; ignored without taa)'}
        # generated:quality end
    Session:
      type: object
      properties:
        id: {type: string}
        desc: {$ref: '#/components/schemas/FrameDesc'}
        fps: {type: number}
        refine_ms: {type: number}
        bitrate_kbps: {type: number, description: 'video: the bitrate asked for (the default of its size when 0 was sent)'}
        adapt: {type: boolean}
        link:
          type: object
          description: what link adaptation sends at now
          properties:
            target_kbps: {type: number, description: '0: no limit'}
            congested: {type: boolean}
            jpeg_quality: {type: integer}
            scale: {type: number}
            video_encoder: {type: string}
            video_units: {type: integer}
            video_keys: {type: integer}
        input_seq: {type: integer}
        frames_rendered: {type: integer}
        frames_refined: {type: integer, description: 'of frames_rendered, still refinements'}
        refinements_dropped: {type: integer, description: 'of frames_refined, out of date when rendered (newer input came): not encoded, not sent'}
        watchers: {type: integer}
        owned_by_socket: {type: boolean}
