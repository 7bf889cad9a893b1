"""WebSocket sessions (/api/v1/stream): send camera, light and quality changes, receive frames.

The session is created over REST with its whole desc (size, stages, format) so its first frame is
already the one asked for, then watched over the WebSocket (`?session=ID`); close() ends both.
The token travels as the documented subprotocol pair ("bodhi", "bodhi.bearer.<token>").
AsyncSession is the asyncio form; Session runs one on an event loop thread of its own.
"""
from __future__ import annotations

import asyncio
import collections
import json
import struct
import threading
from dataclasses import dataclass, field
from typing import Optional

from .errors import BodhiError

# The binary frame header's first 64 bytes (protocol/PROTOCOL.md, protocol/Stream.h). The
# header-size field says how long the header really is: newer servers may append fields.
_HEADER = struct.Struct("<4sHHQQBBHIIffffIQ")
HEADER_MIN_SIZE = _HEADER.size  # 64
FRAME_MAGIC = b"BODH"
# Version 4 has, at 72, the input path: u32 us from the echoed input's receipt in the server's
# kernel to each of these marks (0xffffffff: the frame answers no input read off a socket),
# then at 100 the u32 us the previous frame on this socket took from its first byte to its last
# in the kernel. Version 3 had the same from "applied" on, timed from the read, in 100 bytes.
PATH_MARKS = ("read", "applied", "submitted", "gpu_done", "encoded", "queued", "write_start")
_PATH = struct.Struct("<7II")
_PATH_V3 = struct.Struct("<6II")
_PATH_OFFSET = 72
_NO_PATH = 0xFFFFFFFF
FORMATS = {0: "jpeg", 1: "png", 2: "exr"}
# Upgrade refusals arrive as bare HTTP statuses (the library keeps no body): the codes they mean.
_UPGRADE_CODES = {401: "unauthorized", 403: "forbidden", 404: "unknown_session",
                  429: "too_many_sessions", 503: "busy"}


def _upgrade_refusals():
    """What websockets raises for an upgrade answered with an HTTP status: InvalidStatusCode
    (status_code, headers) up to version 13, InvalidStatus (response) from 14."""
    import websockets.exceptions as x
    return tuple(getattr(x, n) for n in ("InvalidStatusCode", "InvalidStatus") if hasattr(x, n))


@dataclass
class Frame:
    """One binary stream message: one stage of one frame. `payload` is the encoded image as
    sent; `image` the decoded array when the session decodes (None for a format this client
    cannot decode, whose bytes and header fields are still all here)."""
    stage: str
    stage_index: int
    format: str              # "jpeg", "png", "exr", or "format<N>" for a code this client lacks
    format_code: int
    frame_id: int
    input_seq: int           # the newest client seq this frame reflects
    stage_count: int         # messages sharing this frame id
    width: int
    height: int
    gpu_ms: float
    readback_ms: float
    encode_ms: float
    render_ms: float
    payload_size: int
    server_time_us: int
    version: int
    header_size: int
    header: bytes = field(repr=False)   # the whole header, fields this client does not know too
    payload: bytes = field(repr=False)
    image: Optional[object] = field(default=None, repr=False)
    decode_error: Optional[str] = None  # why decoding a known format failed (payload kept)
    # The session's quality.shadow_filter for this frame's input seq: how many moments a
    # shadow_moments EXR holds (None: not known, all four channels are kept).
    shadow_filter: Optional[str] = "vsm"
    # Version 3 on: mark name (PATH_MARKS) -> us after the echoed input reached the server;
    # None when the header has no path or the frame answers no input read off a socket.
    input_path_us: Optional[dict] = None
    prev_write_us: int = 0

    @property
    def decodable(self):
        return self.format in FORMATS.values()

    def decode(self):
        """The image as an array (uint8 for JPEG/PNG, float32 RGBA for EXR), or None when this
        client has no decoder for the frame's format."""
        if self.image is None and self.decodable:
            from .client import decode_image
            self.image = decode_image(self.payload, self.format)
        return self.image

    def values(self):
        """For an EXR frame, the stage's own channels of the decoded image, as
        RenderResult[stage] gives them (view depth for depth, xyz for normals, ...); for JPEG
        and PNG the decoded image; None when the format cannot be decoded."""
        image = self.decode()
        if image is None or self.format != "exr":
            return image
        from .client import stage_values
        return stage_values(self.stage, image, self.shadow_filter)


def parse_frame(data, stage_names=()):
    """A binary stream message as a Frame. Honours the header-size field (never assumes 64)."""
    if len(data) < HEADER_MIN_SIZE:
        raise BodhiError("bad_frame", f"binary message of {len(data)} bytes is shorter than a "
                         "frame header")
    (magic, version, header_size, frame_id, seq, stage, fmt, count, width, height, gpu, readback,
     encode, render, payload_size, server_us) = _HEADER.unpack_from(data, 0)
    if magic != FRAME_MAGIC:
        raise BodhiError("bad_frame", f"frame magic {magic!r}, not {FRAME_MAGIC!r}")
    if header_size < HEADER_MIN_SIZE or header_size > len(data):
        raise BodhiError("bad_frame", f"header size {header_size} in a message of {len(data)} "
                         "bytes")
    name = stage_names[stage] if stage < len(stage_names) else f"stage{stage}"
    path, prev_write = None, 0
    if header_size >= _PATH_OFFSET + _PATH.size:
        *marks, prev_write = _PATH.unpack_from(data, _PATH_OFFSET)
    elif header_size >= _PATH_OFFSET + _PATH_V3.size:
        *marks, prev_write = _PATH_V3.unpack_from(data, _PATH_OFFSET)
        marks = [0 if marks[0] != _NO_PATH else _NO_PATH] + marks
    else:
        marks = [_NO_PATH]
    if marks[0] != _NO_PATH:
        path = dict(zip(PATH_MARKS, marks))
    return Frame(input_path_us=path, prev_write_us=prev_write,stage=name, stage_index=stage, format=FORMATS.get(fmt, f"format{fmt}"),
                 format_code=fmt, frame_id=frame_id, input_seq=seq, stage_count=count,
                 width=width, height=height, gpu_ms=gpu, readback_ms=readback, encode_ms=encode,
                 render_ms=render, payload_size=payload_size, server_time_us=server_us,
                 version=version, header_size=header_size, header=bytes(data[:header_size]),
                 payload=bytes(data[header_size:]))


def _shadow_filter(quality):
    """quality.shadow_filter of a desc's quality ("vsm" when it does not say; None for "auto",
    whose table may choose either)."""
    if quality == "auto":
        return None
    return quality.get("shadow_filter", "vsm") if isinstance(quality, dict) else "vsm"


class AsyncSession:
    """`async with client.async_session(size=(64, 36), stages=["final"]) as s:` then
    `await s.camera(eye=[...])`, `frame = await s.next_frame()`, `async for f in s.frames(): ...`.
    Frames wait in a queue of `max_frames` (the oldest goes first when it is full)."""

    def __init__(self, client, desc=None, fps=0, refine_ms=None, decode=False, max_frames=8,
                 timeout=None):
        from .client import Client
        # A client of its own: the caller's keep-alive connection is not shared across threads.
        self._rest = Client(client.url, client.token, client.timeout, client.validate, 0)
        self._rest._schema = client._schema
        self._token = client.token
        self.desc = dict(desc or {})
        self.fps = fps
        self.refine_ms = refine_ms
        self.decode = decode
        self.max_frames = max_frames
        self.timeout = client.timeout if timeout is None else timeout
        self.id = None
        self.hello = None
        self.frames_dropped = 0   # frames this client dropped because the queue was full
        self._ws = None
        self._reader = None
        self._events = collections.deque()
        self._frames_queued = 0
        self._wake = None
        self._stats_waiters = collections.deque()
        self._seq = 0
        self._stage_names = []
        # (seq from which it applies, quality.shadow_filter), oldest first.
        self._shadow_filters = [(0, _shadow_filter(self.desc.get("quality", {})))]

    async def __aenter__(self):
        await self.open()
        return self

    async def __aexit__(self, *exc):
        await self.close()

    async def _blocking(self, fn, *args, **kw):
        return await asyncio.get_running_loop().run_in_executor(None, lambda: fn(*args, **kw))

    async def open(self):
        import websockets
        import websockets.exceptions
        if self._rest.validate and self.desc:
            await self._blocking(self._rest.check, self.desc)
        self._stage_names = await self._blocking(self._rest.stages)
        created = await self._blocking(self._rest.create_session, self.desc or None,
                                       self.fps or None, self.refine_ms)
        self.id = created["id"]
        url = await self._blocking(self._rest.ws_url, self.id)
        protocols = ["bodhi"] + ([f"bodhi.bearer.{self._token}"] if self._token else [])
        self._wake = asyncio.Event()
        try:
            self._ws = await websockets.connect(url, subprotocols=protocols, compression=None,
                                                max_size=1 << 28, open_timeout=self.timeout)
        except _upgrade_refusals() as e:
            await self._delete()
            status = getattr(e, "status_code", None) or getattr(e.response, "status_code", 0)
            headers = getattr(e, "headers", None) or getattr(getattr(e, "response", None),
                                                             "headers", None) or {}
            retry = headers.get("Retry-After")
            raise BodhiError(_UPGRADE_CODES.get(status, "upgrade_refused"),
                             f"WebSocket upgrade refused with HTTP {status}", "",
                             status, float(retry) if retry else None) from None
        except (OSError, asyncio.TimeoutError, websockets.exceptions.WebSocketException) as e:
            await self._delete()
            raise BodhiError("unreachable", f"{url}: {e}") from None
        try:
            first = await asyncio.wait_for(self._ws.recv(), self.timeout)
            msg = json.loads(first)
            if msg.get("type") == "error":
                raise BodhiError.from_message(msg)
            if msg.get("type") != "hello":
                raise BodhiError("bad_message", f"expected hello, got {first[:100]!r}")
        except BaseException:
            await self.close()
            raise
        self.hello = msg
        quality = msg.get("desc", {}).get("quality")
        if quality is not None:
            self._shadow_filters = [(0, _shadow_filter(quality))]
        self._reader = asyncio.ensure_future(self._read())
        return self

    async def _read(self):
        import websockets
        import websockets.exceptions
        try:
            async for msg in self._ws:
                if isinstance(msg, bytes):
                    try:
                        frame = parse_frame(msg, self._stage_names)
                    except BodhiError as e:  # a message we cannot read is reported, not fatal
                        self._push(e)
                        continue
                    frame.shadow_filter = [f for s, f in self._shadow_filters
                                           if s <= frame.input_seq][-1]
                    if self.decode:
                        try:
                            frame.decode()
                        except Exception as e:  # delivered all the same, with its bytes
                            frame.decode_error = str(e)
                    self._push(frame)
                    continue
                m = json.loads(msg)
                kind = m.get("type")
                if kind == "stats":
                    while self._stats_waiters:
                        f = self._stats_waiters.popleft()
                        if not f.done():
                            f.set_result(m)
                            break
                elif kind == "error":
                    self._push(BodhiError.from_message(m))
                elif kind == "session_ended":
                    self._push(BodhiError("session_ended", "the server ended the session"))
                elif kind == "hello":
                    self.hello = m
        except websockets.exceptions.ConnectionClosed as e:
            self._push(BodhiError("closed", f"connection closed ({e.code} {e.reason})".strip()))
            return
        self._push(BodhiError("closed", "connection closed"))

    def _push(self, event):
        if isinstance(event, Frame):
            if self._frames_queued >= self.max_frames:
                for i, e in enumerate(self._events):
                    if isinstance(e, Frame):
                        del self._events[i]
                        self._frames_queued -= 1
                        self.frames_dropped += 1
                        break
            self._frames_queued += 1
        self._events.append(event)
        self._wake.set()
        for f in self._stats_waiters:
            if isinstance(event, BodhiError) and event.code in ("closed", "session_ended") \
                    and not f.done():
                f.set_exception(event)

    async def next_frame(self, timeout=None, min_seq=None):
        """The next frame (of at least input seq `min_seq`: the first that reflects that
        message). Raises BodhiError for an error message the server sent meanwhile, and
        TimeoutError after `timeout` seconds (default the client's)."""
        timeout = self.timeout if timeout is None else timeout
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            while self._events:
                e = self._events.popleft()
                if isinstance(e, BodhiError):
                    if e.code in ("closed", "session_ended"):
                        self._events.appendleft(e)  # stays: every later call sees it too
                    raise e
                self._frames_queued -= 1
                if min_seq is None or e.input_seq >= min_seq:
                    return e
            self._wake.clear()
            left = deadline - loop.time()
            if left <= 0:
                raise TimeoutError(f"no frame within {timeout} s")
            try:
                await asyncio.wait_for(self._wake.wait(), left)
            except asyncio.TimeoutError:
                pass

    async def frame_set(self, timeout=None, min_seq=None):
        """Every stage of one frame: {stage name: Frame}, all of one frame id."""
        frames = {}
        frame_id = None
        while True:
            f = await self.next_frame(timeout, min_seq)
            if f.frame_id != frame_id:
                frames, frame_id = {}, f.frame_id
            frames[f.stage] = f
            if len(frames) >= f.stage_count:
                return frames

    async def frames(self, count=None, timeout=None):
        """Frames as they come: `async for frame in s.frames(10): ...`."""
        n = 0
        while count is None or n < count:
            yield await self.next_frame(timeout)
            n += 1

    async def send(self, kind, **fields):
        """Sends one message {"type": kind, "seq": n, ...} and returns its seq."""
        self._seq += 1
        msg = {"type": kind, "seq": self._seq}
        msg.update({k: v for k, v in fields.items() if v is not None})
        from .client import _plain
        await self._ws.send(json.dumps(_plain(msg)))
        return self._seq

    async def _send_desc(self, kind, **fields):
        patch = {k: v for k, v in fields.items() if v is not None}
        if self._rest.validate:
            await self._blocking(self._rest.check, patch)
        seq = await self.send(kind, **patch)
        q = patch.get("quality")
        if q == "auto" or (isinstance(q, dict) and "shadow_filter" in q):
            self._shadow_filters.append((seq, _shadow_filter(q)))
        return seq

    async def camera(self, eye=None, target=None, up=None, fov_deg=None, near=None, far=None):
        """Moves the camera (unset parts keep their value); returns the message's seq."""
        cam = {k: v for k, v in (("eye", eye), ("target", target), ("up", up),
                                 ("fov_deg", fov_deg), ("near", near), ("far", far))
               if v is not None}
        return await self._send_desc("camera", camera=cam)

    async def reset_camera(self):
        """Back to the scene's framing camera."""
        self._seq += 1  # send() drops None values; here null is the message
        await self._ws.send(json.dumps({"type": "patch", "seq": self._seq, "camera": None}))
        return self._seq

    async def light(self, direction=None, color=None, intensity=None, point_lights=None,
                    exposure=None, sky=None):
        lt = {k: v for k, v in (("direction", direction), ("color", color),
                                ("intensity", intensity)) if v is not None}
        return await self._send_desc("light", light=lt or None, point_lights=point_lights,
                                     exposure=exposure, sky=sky)

    async def quality(self, quality=None, jpeg_quality=None, **knobs):
        """`s.quality(ssao_samples=4)`, `s.quality("auto")`, `s.quality({"...": ...})`."""
        q = quality if quality is not None else (knobs or None)
        if isinstance(q, dict) and knobs and quality is not None:
            q = dict(q, **knobs)
        return await self._send_desc("quality", quality=q, jpeg_quality=jpeg_quality)

    async def stages(self, stages):
        return await self._send_desc("stages", stages=[stages] if isinstance(stages, str)
                                     else list(stages))

    async def resize(self, width, height):
        return await self._send_desc("resize", width=width, height=height)

    async def patch(self, **desc):
        """Any FrameDesc fields at once (format, scene, sky, camera...)."""
        return await self._send_desc("patch", **desc)

    async def stream(self, fps=None, refine_ms=None):
        """fps 0: render on change only; else continuously. refine_ms: still refinement."""
        return await self.send("stream", fps=fps, refine_ms=refine_ms)

    async def stats(self, timeout=None):
        """The server's counters for this socket and session (frames_sent, frames_dropped, ...)."""
        fut = asyncio.get_running_loop().create_future()
        self._stats_waiters.append(fut)
        await self._ws.send(json.dumps({"type": "stats"}))
        return await asyncio.wait_for(fut, self.timeout if timeout is None else timeout)

    async def _delete(self):
        if self.id is None:
            return
        try:
            await self._blocking(self._rest.delete_session, self.id)
        except BodhiError:
            pass  # already gone (ended, or idle-expired)
        self.id = None

    async def close(self):
        """Closes the socket and deletes the session."""
        if self._ws is not None:
            await self._ws.close()
        if self._reader is not None:
            try:
                await asyncio.wait_for(self._reader, 5)
            except (asyncio.TimeoutError, asyncio.CancelledError):
                self._reader.cancel()
            self._reader = None
        await self._delete()
        self._rest.close()


class Session:
    """The blocking form of AsyncSession, on an event loop thread of its own:

        with client.session(size=(64, 36), stages=["final", "depth"], decode=True) as s:
            s.camera(eye=[2, 1, 3])
            for frame in s.frames(4): ...
    """

    def __init__(self, client, desc=None, **kw):
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="bodhi-session",
                                        daemon=True)
        self._thread.start()
        self._async = AsyncSession(client, desc, **kw)
        try:
            self._call(self._async.open())
        except BaseException:
            self._stop()
            raise

    def _call(self, coro):
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result()

    def _stop(self):
        if self._loop.is_running():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5)
        if not self._loop.is_running():
            self._loop.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __getattr__(self, name):
        # id, hello, desc, frames_dropped, decode, ...
        if name == "_async":
            raise AttributeError(name)
        return getattr(self._async, name)

    def next_frame(self, timeout=None, min_seq=None) -> Frame:
        return self._call(self._async.next_frame(timeout, min_seq))

    def frame_set(self, timeout=None, min_seq=None):
        return self._call(self._async.frame_set(timeout, min_seq))

    def frames(self, count=None, timeout=None):
        n = 0
        while count is None or n < count:
            yield self.next_frame(timeout)
            n += 1

    def camera(self, **kw):
        return self._call(self._async.camera(**kw))

    def reset_camera(self):
        return self._call(self._async.reset_camera())

    def light(self, **kw):
        return self._call(self._async.light(**kw))

    def quality(self, quality=None, jpeg_quality=None, **knobs):
        return self._call(self._async.quality(quality, jpeg_quality, **knobs))

    def stages(self, stages):
        return self._call(self._async.stages(stages))

    def resize(self, width, height):
        return self._call(self._async.resize(width, height))

    def patch(self, **desc):
        return self._call(self._async.patch(**desc))

    def stream(self, fps=None, refine_ms=None):
        return self._call(self._async.stream(fps, refine_ms))

    def send(self, kind, **fields):
        return self._call(self._async.send(kind, **fields))

    def stats(self, timeout=None):
        return self._call(self._async.stats(timeout))

    def close(self):
        if self._loop.is_closed():
            return
        try:
            self._call(self._async.close())
        finally:
            self._stop()
