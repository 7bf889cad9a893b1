"""REST client: the server's metadata, and frames whose stages come back as numpy arrays."""
from __future__ import annotations

import collections
import http.client
import io
import json
import urllib.parse
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .errors import BodhiError
from .exr import ExrError, read_exr
from .schema import Schema

# Every request the client makes, by name: (method, path). Nothing is sent to a path outside this
# table, and tests/clients/python_client_test.py checks each entry against protocol/openapi.yaml.
ENDPOINTS = {
    "health": ("GET", "/api/v1/health"),
    "info": ("GET", "/api/v1/info"),
    "schema": ("GET", "/api/v1/schema"),
    "stages": ("GET", "/api/v1/stages"),
    "scenes": ("GET", "/api/v1/scenes"),
    "render": ("POST", "/api/v1/render"),
    "create_session": ("POST", "/api/v1/sessions"),
    "list_sessions": ("GET", "/api/v1/sessions"),
    "get_session": ("GET", "/api/v1/sessions/{id}"),
    "update_session": ("PATCH", "/api/v1/sessions/{id}"),
    "delete_session": ("DELETE", "/api/v1/sessions/{id}"),
    "stream": ("GET", "/api/v1/stream"),  # the WebSocket upgrade (session.py)
}

# What each stage's raw buffer holds (docs/stages.md) and so which of the EXR's R, G, B, A
# channels carry its values: depth's G is linear view depth in view units (R is device z/w),
# normals' xyz is the world normal (A roughness), shadow and ssao are one value in R.
# shadow_moments holds 2 moments for VSM and 4 for EVSM (the frame's quality.shadow_filter).
# Each stage's channels are consecutive, so its values are a view of the raw buffer.
STAGE_CHANNELS = {
    "depth": (1,),
    "normals": (0, 1, 2),
    "shadow_moments": (0, 1),
    "shadow": (0,),
    "diffuse": (0, 1, 2),
    "specular": (0, 1, 2),
    "reflection": (0, 1, 2),
    "composite": (0, 1, 2),
    "ssao": (0,),
    "final": (0, 1, 2),
}

_MIME_FORMAT = {"image/jpeg": "jpeg", "image/png": "png", "image/x-exr": "exr"}


def _plain(v):
    """numpy scalars and arrays as the JSON types they stand for."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


def _floats(header):
    try:
        return float(header) if header is not None else None
    except ValueError:
        return None


def parse_pass_times(header):
    """X-Bodhi-Gpu-Ms ("gbuffer=0.412,shadow_moments=0.950,...") as an ordered dict of ms."""
    out = {}
    for part in (header or "").split(","):
        name, _, value = part.partition("=")
        if name and value:
            try:
                out[name.strip()] = float(value)
            except ValueError:
                pass
    return out


def stage_values(stage, rgba, shadow_filter="vsm"):
    """The stage's own channels (STAGE_CHANNELS) of its raw (h, w, 4) float32 buffer: a view,
    not a copy. A shadow_moments buffer of EVSM (or of a filter not known, None) keeps all four."""
    channels = STAGE_CHANNELS.get(stage, (0, 1, 2, 3))
    if stage == "shadow_moments" and shadow_filter != "vsm":
        channels = (0, 1, 2, 3)
    lo, n = channels[0], len(channels)  # contiguous channels: a slice, so a view
    return rgba[..., lo] if n == 1 else rgba[..., lo:lo + n]


def decode_image(data, fmt):
    """JPEG or PNG bytes as a uint8 (height, width, channels) array (Pillow), EXR bytes as
    (height, width, 4) float32 (our own reader)."""
    if fmt == "exr":
        return read_exr(data).rgba()
    try:
        from PIL import Image
    except ImportError as e:  # python3-pil: only needed to decode JPEG and PNG
        raise BodhiError("decoder_missing",
                         f"decoding {fmt} needs Pillow (Debian: python3-pil): {e}") from None
    with Image.open(io.BytesIO(data)) as im:
        return np.asarray(im.convert("RGBA" if im.mode in ("RGBA", "LA", "P") else "RGB"))


@dataclass
class StageImage:
    """One stage of a render: what `POST /api/v1/render` answered for it."""
    stage: str
    format: str                     # jpeg, png or exr
    data: bytes                     # the encoded image as the server sent it
    raw: np.ndarray                 # exr: (h, w, 4) float32 as the file holds it; else uint8
    values: np.ndarray              # the stage's own channels (STAGE_CHANNELS) of `raw`
    frame_id: Optional[int]
    gpu_ms: dict                    # per pass, in execution order (X-Bodhi-Gpu-Ms)
    gpu_total_ms: Optional[float]
    readback_ms: Optional[float]
    render_ms: Optional[float]
    encode_ms: Optional[float]
    latency_ms: Optional[float]
    encoder: Optional[str]
    etag: Optional[str]
    cache: str                      # "miss" / "hit" (the server's frame cache) / "not_modified"
    quality: dict                   # the knobs it rendered with (X-Bodhi-Quality-Settings)
    headers: dict = field(repr=False, default_factory=dict)


class RenderResult:
    """Every asked stage of one desc. `result["depth"]` (or `result.stages["depth"]`) is the
    stage's values as a numpy array; `result.images["depth"]` has its bytes, headers and timings.
    POST /render answers one stage per request, so each stage is its own frame of the same desc,
    which runs the passes that stage needs: `gpu_ms["final"]` is the per-pass GPU time of the
    final stage's frame (every pass), `gpu_ms["depth"]` that of the depth stage's (fewer),
    `frame_id["final"]` its frame id."""

    def __init__(self, desc, images):
        self.desc = desc
        self.images = images

    @property
    def stages(self):
        return {name: im.values for name, im in self.images.items()}

    @property
    def raw(self):
        return {name: im.raw for name, im in self.images.items()}

    @property
    def gpu_ms(self):
        """{stage: {pass: ms}}, passes in execution order (X-Bodhi-Gpu-Ms)."""
        return {name: im.gpu_ms for name, im in self.images.items()}

    @property
    def frame_id(self):
        """{stage: frame id} (X-Bodhi-Frame-Id)."""
        return {name: im.frame_id for name, im in self.images.items()}

    def __getitem__(self, stage):
        return self.images[stage].values

    def __iter__(self):
        return iter(self.images)

    def __len__(self):
        return len(self.images)

    def __repr__(self):
        shapes = ", ".join(f"{n}: {im.values.shape} {im.values.dtype}"
                           for n, im in self.images.items())
        return f"RenderResult({shapes})"


class Client:
    """A Bodhi server at `url` ("http://127.0.0.1:8080"). `token` is one of its --token-file
    tokens, sent as `Authorization: Bearer` (and on sessions as the WebSocket subprotocol).

    One Client holds one keep-alive connection: use one per thread. Every error the server
    answers, and every desc value the server's schema refuses before it is sent, is a
    BodhiError."""

    def __init__(self, url="http://127.0.0.1:8080", token=None, timeout=60.0, validate=True,
                 cache_size=32):
        u = urllib.parse.urlsplit(url if "//" in url else "http://" + url)
        if u.scheme not in ("http", "https"):
            raise ValueError(f"url must be http:// or https://, not {url!r}")
        self.url = f"{u.scheme}://{u.netloc}{u.path.rstrip('/')}"
        self._scheme, self._host, self._prefix = u.scheme, u.hostname, u.path.rstrip("/")
        self._port = u.port or (443 if u.scheme == "https" else 80)
        self.token = token
        self.timeout = timeout
        self.validate = validate
        self._conn = None
        self._schema = None
        self._stage_names = None
        # ETag reuse: request body -> the StageImage it answered, newest last.
        self._cache = collections.OrderedDict()
        self._cache_size = cache_size

    # --- plumbing -------------------------------------------------------------------------------

    def close(self):
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _connection(self):
        if self._conn is None:
            cls = http.client.HTTPSConnection if self._scheme == "https" else \
                http.client.HTTPConnection
            self._conn = cls(self._host, self._port, timeout=self.timeout)
        return self._conn

    def auth_headers(self):
        return {"Authorization": f"Bearer {self.token}"} if self.token else {}

    def request(self, endpoint, body=None, headers=None, ok=(200,), **path_args):
        """Sends the ENDPOINTS entry `endpoint`; returns (status, headers, body bytes) for a
        status in `ok` (and 304), raises BodhiError for any other answer."""
        method, path = ENDPOINTS[endpoint]
        path = self._prefix + path.format(**{k: urllib.parse.quote(str(v), safe="")
                                             for k, v in path_args.items()})
        h = self.auth_headers()
        if body is not None:
            body = json.dumps(_plain(body)).encode()
            h["Content-Type"] = "application/json"
        h.update(headers or {})
        for attempt in (0, 1):
            conn = self._connection()
            try:
                conn.request(method, path, body, h)
                r = conn.getresponse()
                data = r.read()
                break
            except (http.client.RemoteDisconnected, BrokenPipeError, ConnectionResetError,
                    http.client.CannotSendRequest) as e:
                # A kept-alive connection the server closed meanwhile: once more on a new one.
                self.close()
                if attempt:
                    raise BodhiError("unreachable", f"{method} {path}: {e}") from None
            except (OSError, http.client.HTTPException) as e:
                self.close()
                raise BodhiError("unreachable", f"{self.url}: {e}") from None
        hdrs = {k.lower(): v for k, v in r.getheaders()}
        if r.getheader("connection", "").lower() == "close":
            self.close()
        if r.status in ok or r.status == 304:
            return r.status, hdrs, data
        raise BodhiError.from_response(r.status, hdrs, data)

    def _json(self, endpoint, **kw):
        return json.loads(self.request(endpoint, **kw)[2])

    # --- metadata -------------------------------------------------------------------------------

    def health(self):
        """{"status": "ok"}; "draining" or "down" (HTTP 503) are returned, not raised."""
        return json.loads(self.request("health", ok=(200, 503))[2])

    def info(self):
        """Version, GL renderer, device, ports, limits, auth (GET /api/v1/info)."""
        return self._json("info")

    def scenes(self):
        """{"scenes": [...], "skies": [...], "loaded", "details": [...]}."""
        return self._json("scenes")

    def stages(self):
        """The stage names in pipeline order (their index is the stream header's stage byte)."""
        if self._stage_names is None:
            self._stage_names = [s["name"] for s in self._json("stages")["stages"]]
        return list(self._stage_names)

    def schema(self, refresh=False) -> Schema:
        """Every knob and range, typed (GET /api/v1/schema); fetched once per Client."""
        if self._schema is None or refresh:
            self._schema = Schema.from_json(self._json("schema"))
        return self._schema

    def check(self, desc):
        """Raises BodhiError for the first value of `desc` the server's schema refuses."""
        self.schema().check(desc)

    # --- rendering ------------------------------------------------------------------------------

    @staticmethod
    def build_desc(camera=None, light=None, quality=None, size=None, stages=None, format=None,
                   scene=None, sky=None, exposure=None, point_lights=None, jpeg_quality=None,
                   jpeg_chroma=None, desc=None):
        """A FrameDesc dict from keyword arguments; `desc` is merged under them."""
        d = dict(desc or {})
        if size is not None:
            d["width"], d["height"] = size
        for key, value in (("camera", camera), ("light", light), ("quality", quality),
                           ("scene", scene), ("sky", sky), ("exposure", exposure),
                           ("point_lights", point_lights), ("jpeg_quality", jpeg_quality),
                           ("jpeg_chroma", jpeg_chroma), ("format", format)):
            if value is not None:
                d[key] = value
        if stages is not None:
            d.pop("stage", None)
            d["stages"] = [stages] if isinstance(stages, str) else list(stages)
        return _plain(d)

    def render(self, camera=None, light=None, quality=None, size=None, stages=("final",),
               format="exr", scene=None, sky=None, exposure=None, point_lights=None,
               jpeg_quality=None, jpeg_chroma=None, desc=None, validate=None) -> RenderResult:
        """Renders `stages` of one desc and returns them as arrays.

        camera   {"eye": [x,y,z], "target": [...], "up": [...], "fov_deg", "near", "far"}
        light    {"direction", "color", "intensity"};  quality: knobs dict or "auto"
        size     (width, height);  format: "exr" (default: the stages' real values as float32),
                 "png" or "jpeg" (the display view, uint8)
        Each stage is one POST /api/v1/render (the REST API answers one image per request). A
        desc answered before is asked for with If-None-Match, and a 304 reuses its arrays."""
        d = self.build_desc(camera, light, quality, size, None, format, scene, sky, exposure,
                            point_lights, jpeg_quality, jpeg_chroma, desc)
        names = [stages] if isinstance(stages, str) else list(stages)
        if not names:
            raise BodhiError("invalid_field", "must name at least one stage", "stages")
        d.pop("stages", None)
        d.pop("stage", None)
        if self.validate if validate is None else validate:
            self.check(d)
        images = {}
        for name in names:
            images[name] = self._render_stage(dict(d, stage=name))
        return RenderResult(d, images)

    def render_bytes(self, desc):
        """POST /api/v1/render with `desc` as it is (one stage): (bytes, headers)."""
        _, headers, data = self.request("render", body=desc)
        return data, headers

    def _render_stage(self, body):
        key = json.dumps(body, sort_keys=True)
        cached = self._cache.get(key)
        headers = {"If-None-Match": cached.etag} if cached is not None and cached.etag else {}
        status, h, data = self.request("render", body=body, headers=headers)
        if status == 304 and cached is not None:
            self._cache.move_to_end(key)
            im = StageImage(**{**cached.__dict__, "cache": "not_modified"})
            return im
        im = self._stage_image(body, h, data)
        if self._cache_size > 0 and im.etag:
            self._cache[key] = im
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        return im

    @staticmethod
    def _stage_image(body, h, data):
        stage = body["stage"]
        fmt = _MIME_FORMAT.get(h.get("content-type", "").split(";")[0].strip(), "exr")
        quality = {}
        for part in h.get("x-bodhi-quality-settings", "").split(","):
            k, _, v = part.partition("=")
            if k:
                quality[k] = v
        try:
            raw = decode_image(data, fmt)
        except (ExrError, OSError, ValueError) as e:  # Pillow's errors are OSErrors
            raise BodhiError("bad_image", f"{stage}: {e}") from None
        # Shared with the ETag cache (a 304 hands the same arrays out again): read-only.
        raw.setflags(write=False)
        # The filter rendered with (quality=auto may choose it), else the one asked for.
        asked = body.get("quality", {})
        shadow_filter = quality.get("shadow_filter") or (
            None if asked == "auto" else asked.get("shadow_filter", "vsm"))
        values = stage_values(stage, raw, shadow_filter) if fmt == "exr" else raw
        fid = h.get("x-bodhi-frame-id")
        return StageImage(
            stage=stage, format=fmt, data=data, raw=raw, values=values,
            frame_id=int(fid) if fid and fid.isdigit() else None,
            gpu_ms=parse_pass_times(h.get("x-bodhi-gpu-ms")),
            gpu_total_ms=_floats(h.get("x-bodhi-gpu-total-ms")),
            readback_ms=_floats(h.get("x-bodhi-readback-ms")),
            render_ms=_floats(h.get("x-bodhi-render-ms")),
            encode_ms=_floats(h.get("x-bodhi-encode-ms")),
            latency_ms=_floats(h.get("x-bodhi-frame-latency-ms")),
            encoder=h.get("x-bodhi-encoder"), etag=h.get("etag"),
            cache=h.get("x-bodhi-cache", "miss"), quality=quality, headers=h)

    # --- sessions -------------------------------------------------------------------------------

    def create_session(self, desc=None, fps=None, refine_ms=None):
        body = {}
        if desc is not None:
            body["desc"] = desc
        if fps is not None:
            body["fps"] = fps
        if refine_ms is not None:
            body["refine_ms"] = refine_ms
        return json.loads(self.request("create_session", body=body, ok=(201,))[2])

    def sessions(self):
        return self._json("list_sessions")["sessions"]

    def get_session(self, session_id):
        return self._json("get_session", id=session_id)

    def update_session(self, session_id, desc=None, fps=None, refine_ms=None, seq=None):
        body = {k: v for k, v in (("desc", desc), ("fps", fps), ("refine_ms", refine_ms),
                                  ("seq", seq)) if v is not None}
        return json.loads(self.request("update_session", body=body, id=session_id)[2])

    def delete_session(self, session_id):
        self.request("delete_session", ok=(204,), id=session_id)

    def session(self, size=None, stages=None, format=None, fps=0, refine_ms=None, decode=False,
                **desc):
        """A WebSocket Session (session.py) on a new session of this desc."""
        from .session import Session
        return Session(self, self.build_desc(size=size, stages=stages, format=format, **desc),
                       fps=fps, refine_ms=refine_ms, decode=decode)

    def async_session(self, size=None, stages=None, format=None, fps=0, refine_ms=None,
                      decode=False, **desc):
        """The asyncio form: `async with client.async_session(...) as s:`."""
        from .session import AsyncSession
        return AsyncSession(self, self.build_desc(size=size, stages=stages, format=format,
                                                  **desc),
                            fps=fps, refine_ms=refine_ms, decode=decode)

    def ws_url(self, session_id=None):
        """ws://host:port/api/v1/stream[?session=ID] for this server (its info's ws_port when a
        deployment serves the WebSocket on a port of its own)."""
        info = self.info()
        port = self._port
        if info.get("ws_port") and info.get("http_port") and info["ws_port"] != info["http_port"]:
            port = info["ws_port"]
        scheme = "wss" if self._scheme == "https" else "ws"
        host = f"[{self._host}]" if ":" in self._host else self._host
        path = self._prefix + info.get("ws_path", ENDPOINTS["stream"][1])
        q = f"?session={urllib.parse.quote(session_id)}" if session_id else ""
        return f"{scheme}://{host}:{port}{path}{q}"


__all__ = ["Client", "RenderResult", "StageImage", "ENDPOINTS", "STAGE_CHANNELS",
           "decode_image", "parse_pass_times"]
