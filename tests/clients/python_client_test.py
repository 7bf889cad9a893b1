"""The Python client (clients/python/bodhi_client) against a real `bodhi serve` (llvmpipe in CI).

Run by ctest (tests/clients/CMakeLists.txt) as
    BODHI_BIN=build/app/bodhi BODHI_EXR_TOOL=build/tests/clients/bodhi_exr_tool \
        /usr/bin/python3 -m pytest -q tests/clients/python_client_test.py
One server for the whole file (tokens, --max-size 256, 3 sessions per token), frames of 64x36
with a cheap shadow map and sky occlusion, so the file runs in well under a minute on llvmpipe.
"""
import asyncio
import os
import re
import struct
import subprocess
import sys
import time
import zlib

import numpy as np
import pytest
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "clients", "python"))

from bodhi_client import (ENDPOINTS, STAGE_CHANNELS, BodhiError, Client, ExrError,  # noqa: E402
                          Range, parse_frame, read_exr)

TOKEN = "py-client-test-token-0123456789"
SIZE = (64, 36)
# Cheap on llvmpipe; every stage still runs.
SMALL = {"quality": {"shadow_map_size": 256, "ssao_samples": 4, "poisson_taps": 4,
                     "sky_occlusion_directions": 4, "sky_occlusion_size": 32,
                     "ssao_blur_taps": 4},
         "point_lights": {"count": 2}}
CAMERA = {"eye": [2.0, 1.2, 2.5], "target": [0.0, 0.5, 0.0]}


def tool(*args):
    exe = os.environ.get("BODHI_EXR_TOOL")
    if not exe:
        pytest.skip("BODHI_EXR_TOOL is not set (ctest sets it)")
    subprocess.run([exe, *args], check=True, capture_output=True, timeout=30)


def openexr_decode(path, tmp_path):
    """RGBA float32 of an EXR file as OpenEXR (the server's own decoder) reads it."""
    out = tmp_path / (os.path.basename(path) + ".f32")
    tool("decode", str(path), str(out))
    data = out.read_bytes()
    w, h = struct.unpack_from("<ii", data)
    return np.frombuffer(data, np.float32, w * h * 4, 8).reshape(h, w, 4)


def same_bits(a, b):
    return a.shape == b.shape and a.dtype == b.dtype and \
        np.array_equal(a.view(np.uint32), b.view(np.uint32))


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    exe = os.environ.get("BODHI_BIN", os.path.join(ROOT, "build", "app", "bodhi"))
    d = tmp_path_factory.mktemp("serve")
    tokens = d / "tokens"
    tokens.write_text("# the test's one token\n" + TOKEN + "\n")
    log = open(d / "serve.log", "w+")
    proc = subprocess.Popen([exe, "serve", "--port", "0", "--token-file", str(tokens),
                             "--max-size", "256", "--max-sessions-per-token", "3"],
                            stdout=log, stderr=subprocess.STDOUT)
    url = None
    deadline = time.time() + 60
    while time.time() < deadline and url is None:
        if proc.poll() is not None:
            break
        log.seek(0)
        m = re.search(r"^bodhi serve: listening on (http://\S+)", log.read(), re.M)
        if m:
            url = m.group(1).rstrip("/")
        else:
            time.sleep(0.1)
    if url is None:
        proc.kill()
        log.seek(0)
        pytest.fail("server did not start:\n" + log.read())
    try:
        while Client(url).health()["status"] != "ok" and time.time() < deadline:
            time.sleep(0.1)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


@pytest.fixture()
def client(server):
    with Client(server, token=TOKEN) as c:
        yield c


def test_metadata_comes_back_as_the_server_sends_it(client):
    assert client.health() == {"status": "ok"}
    info = client.info()
    assert info["name"] == "bodhi" and info["auth"]["required"] is True
    assert info["limits"]["max_image_side"] == 256
    assert "default" in client.scenes()["scenes"]
    assert client.stages()[0] == "depth" and client.stages()[-1] == "final"
    # Every stage the server has, the client knows which channels carry its values.
    assert set(client.stages()) == set(STAGE_CHANNELS)
    # The typed schema is the server's JSON, knob by knob (no bound is kept in the client).
    schema = client.schema()
    raw = client._json("schema")
    assert [k["name"] for k in raw["quality"]] == list(schema.quality)
    assert [f["path"] for f in raw["fields"]] == list(schema.fields)
    for j in raw["quality"] + raw["fields"]:
        k = schema.quality[j["name"]] if "name" in j else schema.fields[j["path"]]
        assert (k.type, k.default, k.description) == (j["type"], j.get("default"),
                                                      j["description"])
        if "range" in j:
            r = j["range"]
            assert k.range == Range(r["min"], r["max"], r["min_open"], r["max_open"])
        assert k.values == (tuple(j["values"]) if "values" in j else None)
    assert schema.quality["shadow_map_size"].type == "integer"
    assert schema.fields["camera.fov_deg"].range.lo_open  # an open bound, (lo, hi)


def test_every_stage_matches_the_exr_the_server_writes_bit_for_bit(client, tmp_path):
    stages = client.stages()
    r = client.render(camera=CAMERA, size=SIZE, stages=stages, desc=SMALL)
    assert list(r) == stages
    for s in stages:
        # The same desc asked for without the client's code: the server's EXR, the same bytes.
        data, headers = client.render_bytes(dict(r.desc, stage=s))
        assert headers["content-type"] == "image/x-exr" and data == r.images[s].data, s
        path = tmp_path / f"{s}.exr"
        path.write_bytes(data)
        ref = openexr_decode(path, tmp_path)
        assert same_bits(r.raw[s], ref), s
        ch = STAGE_CHANNELS[s]
        assert same_bits(np.ascontiguousarray(r[s]),
                         np.ascontiguousarray(ref[..., ch[0]] if len(ch) == 1 else
                                              ref[..., list(ch)])), s
        assert r[s].dtype == np.float32
        if s != "shadow_moments":  # that one is at the shadow map's size
            assert r[s].shape[:2] == (SIZE[1], SIZE[0]), s
    # Depth is linear view depth (view units): nearer than the far plane, beyond the near one.
    depth = r["depth"]
    scene = depth[r.raw["depth"][..., 0] < 1]
    assert scene.size > 0 and scene.min() > 0.05 and scene.max() < 100
    assert 0.5 < np.median(scene) < 20
    # Normals are unit vectors in [-1, 1] wherever there is a surface.
    n = r["normals"][r.raw["depth"][..., 0] < 1]
    assert np.all(np.abs(n) <= 1.0 + 1e-3)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=2e-2)
    assert r["shadow_moments"].shape == (256, 256, 2)  # VSM: two moments
    evsm = client.render(camera=CAMERA, size=SIZE, stages=["shadow_moments"],
                         quality=dict(SMALL["quality"], shadow_filter="evsm"),
                         point_lights=SMALL["point_lights"])
    assert evsm["shadow_moments"].shape == (256, 256, 4)  # EVSM: four
    assert (evsm["shadow_moments"][..., 2] < 0).all()  # w- = -exp(-c x)
    assert 0.0 <= r["final"].min() and r["final"].max() <= 1.0
    # Per-pass GPU times and the frame id come from the headers.
    # Per-pass GPU times and the frame id come from each stage's headers: the final stage's
    # frame runs every pass (but a shadow map it reuses), the depth stage's only what depth needs.
    final_passes = r.gpu_ms["final"]
    assert {"gbuffer", "composite", "final"} <= set(final_passes)
    assert all(v >= 0 for v in final_passes.values())
    assert "gbuffer" in r.gpu_ms["depth"] and len(r.gpu_ms["depth"]) < len(final_passes)
    assert list(r.gpu_ms["final"]) == list(r.images["final"].headers["x-bodhi-gpu-ms"]
                                            .replace("=", ",").split(",")[0::2])
    ids = list(r.frame_id.values())
    assert all(isinstance(i, int) for i in ids) and len(set(ids)) == len(ids)


def test_the_exr_reader_matches_openexr_for_each_compression(client, tmp_path):
    data, _ = client.render_bytes(dict(camera=CAMERA, width=SIZE[0], height=SIZE[1],
                                       stage="composite", format="exr", **SMALL))
    src = tmp_path / "composite.exr"
    src.write_bytes(data)
    assert read_exr(data).compression == "zip"  # what the server writes
    for comp in ("none", "rle", "zips", "zip"):
        for half in ((), ("half",)):
            out = tmp_path / f"c_{comp}{'_'.join(half)}.exr"
            tool("rewrite", str(src), str(out), comp, *half)
            mine = read_exr(out)
            assert mine.compression == comp
            assert same_bits(mine.rgba(), openexr_decode(out, tmp_path)), (comp, half)
    tool("rewrite", str(src), str(tmp_path / "piz.exr"), "piz")
    with pytest.raises(ExrError, match="piz"):
        read_exr(tmp_path / "piz.exr")
    with pytest.raises(ExrError):
        read_exr(data[:len(data) // 2])
    # A first block that inflates far past what its lines hold is cut off there, not inflated.
    from bodhi_client import exr
    _, table = exr._read_attributes(data, 8)
    (first,) = struct.unpack_from("<Q", data, table)
    bomb = zlib.compress(b"\0" * (8 << 20))  # 8 KiB for 8 MiB, under the block's 16 KiB
    lines = 16 * SIZE[0] * 4 * 4  # ZIP: 16 lines of 4 float channels
    assert len(bomb) < lines
    with pytest.raises(ExrError, match=f"holds {lines + 1} bytes, its lines need {lines}"):
        read_exr(data[:first + 4] + struct.pack("<i", len(bomb)) + bomb)


def test_a_desc_answered_before_is_reused_through_its_etag(client):
    a = client.render(camera=CAMERA, size=SIZE, stages=["ssao"], desc=SMALL)
    b = client.render(camera=CAMERA, size=SIZE, stages=["ssao"], desc=SMALL)
    assert a.images["ssao"].etag and b.images["ssao"].etag == a.images["ssao"].etag
    assert b.images["ssao"].cache == "not_modified" and same_bits(a["ssao"], b["ssao"])
    moved = client.render(camera=dict(CAMERA, fov_deg=30), size=SIZE, stages=["ssao"],
                          desc=SMALL)
    assert moved.images["ssao"].cache != "not_modified"
    assert moved.images["ssao"].etag != a.images["ssao"].etag


def _bad(schema, case):
    """(a desc with one bad value, its field path, what the message must name), the value and
    the bound both taken from the server's schema."""
    q, f = schema.quality, schema.fields
    if case == "integer below its range":
        r = q["shadow_map_size"].range
        return {"quality": {"shadow_map_size": int(r.lo) - 1}}, "quality.shadow_map_size", str(r)
    if case == "number above its range":
        r = q["bleed_reduction"].range
        return {"quality": {"bleed_reduction": r.hi + 0.5}}, "quality.bleed_reduction", \
            "[%g, %g]" % (r.lo, r.hi)
    if case == "number on an open bound":
        r = f["camera.fov_deg"].range
        return {"camera": dict(CAMERA, fov_deg=r.hi)}, "camera.fov_deg", "(%g, %g)" % (r.lo, r.hi)
    if case == "a coordinate out of the box":
        r = f["camera.eye"].range
        return {"camera": {"eye": [0, 0, r.hi * 2]}}, "camera.eye[2]", \
            "[%g, %g]" % (r.lo, r.hi)
    if case == "a name not among the values":
        return {"quality": {"ssao_method": "hbao"}}, "quality.ssao_method", \
            ", ".join(q["ssao_method"].values)
    if case == "an unknown knob":
        return {"quality": {"ssao_sample": 4}}, "quality.ssao_sample", "unknown field"
    return {"width": float(f["width"].default)}, "width", "must be an integer"


@pytest.mark.parametrize("case", ["integer below its range", "number above its range",
                                  "number on an open bound", "a coordinate out of the box",
                                  "a name not among the values", "an unknown knob",
                                  "a float for an integer"])
def test_a_bad_knob_fails_before_the_request_with_the_servers_own_message(client, monkeypatch,
                                                                           case):
    bad, field, bound = _bad(client.schema(), case)  # the schema is fetched here, not counted
    desc = {**SMALL, **bad} if "quality" not in bad else \
        {**SMALL, "quality": {**SMALL["quality"], **bad["quality"]}}
    sent = []
    real = client.request
    monkeypatch.setattr(client, "request", lambda *a, **k: sent.append(a) or real(*a, **k))
    with pytest.raises(BodhiError) as local:
        client.render(stages=["final"], desc=desc)
    assert sent == [] and local.value.status is None
    assert local.value.code == "invalid_field" and local.value.field == field
    assert bound in local.value.message
    # The server, asked the same, refuses it in the same words.
    with pytest.raises(BodhiError) as remote:
        client.render(stages=["final"], desc=desc, validate=False)
    assert (remote.value.status, remote.value.code, remote.value.field, remote.value.message) == \
        (400, "invalid_field", field, local.value.message)


def test_server_errors_become_one_exception_with_code_field_status(server, client):
    with pytest.raises(BodhiError) as e:
        client.render(size=SIZE, scene="no_such_scene", desc=SMALL)
    assert (e.value.status, e.value.code, e.value.field) == (404, "unknown_scene", "scene")
    with pytest.raises(BodhiError) as e:
        Client(server, token="not-the-token-0123456789").info()
    assert (e.value.status, e.value.code) == (401, "unauthorized")
    with pytest.raises(BodhiError) as e:
        Client(server).scenes()
    assert e.value.status == 401
    assert Client(server).health()["status"] == "ok"  # public without a token
    with pytest.raises(BodhiError) as e:  # within the schema's range, over this server's 256
        client.render(size=(512, 288), desc=SMALL)
    assert (e.value.status, e.value.code) == (413, "too_large")
    # A limit with Retry-After: this token's sessions (3).
    made = []
    try:
        with pytest.raises(BodhiError) as e:
            for _ in range(4):
                made.append(client.create_session(dict(SMALL, width=SIZE[0], height=SIZE[1]))["id"])
        assert (e.value.status, e.value.code) == (429, "too_many_sessions")
        assert e.value.retry_after is not None and e.value.retry_after > 0
    finally:
        for sid in made:
            client.delete_session(sid)


def test_a_session_streams_frames_and_reflects_a_camera_change(client):
    with client.session(size=SIZE, stages=["final", "depth"], decode=True, **SMALL) as s:
        first = s.frame_set(timeout=30)
        assert set(first) == {"final", "depth"}
        f = first["final"]
        assert (f.format, f.width, f.height, f.stage_count) == ("jpeg", 64, 36, 2)
        assert f.image.shape == (36, 64, 3) and f.image.dtype == np.uint8
        assert first["depth"].frame_id == f.frame_id
        seq = s.camera(eye=[-2.5, 0.6, -1.5], target=[0, 0.5, 0])
        moved = s.frame_set(timeout=30, min_seq=seq)
        assert moved["final"].input_seq >= seq and moved["final"].frame_id > f.frame_id
        diff = np.abs(moved["final"].image.astype(int) - f.image.astype(int)).mean()
        assert diff > 5, diff
        # A light message: the next frame (both its stages) reflects it, and is darker.
        seq = s.light(exposure=0.05)
        lit = {f.stage: f for f in s.frames(2, timeout=30)}
        assert set(lit) == {"final", "depth"} and lit["final"].input_seq >= seq
        assert lit["final"].image.mean() < moved["final"].image.mean() - 10
        stats = s.stats()
        assert stats["frames_sent"] >= 2 and stats["session"] == s.id
        # A knob the schema refuses never leaves; one sent anyway comes back as the exception.
        samples = client.schema().quality["ssao_samples"]
        with pytest.raises(BodhiError) as e:
            s.quality(ssao_samples=int(samples.range.hi) + 1)
        assert e.value.status is None and e.value.field == "quality.ssao_samples"
        assert str(samples.range) in e.value.message
        bad = s.send("camera", camera={"fov_deg": 500})
        with pytest.raises(BodhiError) as e:
            s.next_frame(timeout=30)
        assert (e.value.code, e.value.field, e.value.seq) == ("invalid_field", "camera.fov_deg",
                                                               bad)
        sid = s.id
    assert sid not in [x["id"] for x in client.sessions()]  # close() ended it


def test_a_refused_websocket_upgrade_is_the_exception_with_its_status(client, monkeypatch):
    # A session id the server does not know: the upgrade is answered 404 as plain HTTP.
    monkeypatch.setattr(Client, "create_session", lambda self, *a, **k: {"id": "no-such-id"})
    with pytest.raises(BodhiError) as e:
        client.session(size=SIZE, **SMALL)
    assert (e.value.status, e.value.code) == (404, "unknown_session")


def test_the_async_session_gets_exr_frames_with_real_values(client):
    async def run():
        async with client.async_session(size=SIZE, stages=["depth"], format="exr",
                                        decode=True, camera=CAMERA, **SMALL) as s:
            depth = await s.next_frame(timeout=30)
            # A patch that switches the shadow filter: the frames that reflect it hold 4 moments.
            seq = await s.patch(stages=["shadow_moments"],
                                quality=dict(SMALL["quality"], shadow_filter="evsm"))
            return depth, await s.next_frame(timeout=30, min_seq=seq)
    f, moments = asyncio.run(run())
    assert moments.stage == "shadow_moments" and moments.values().shape == (256, 256, 4)
    assert f.format == "exr" and f.image.dtype == np.float32 and f.image.shape == (36, 64, 4)
    # The same desc over REST: the same floats.
    rest = client.render(camera=CAMERA, size=SIZE, stages=["depth"], desc=SMALL)
    assert same_bits(f.image, rest.raw["depth"])
    assert same_bits(np.ascontiguousarray(f.values()), np.ascontiguousarray(rest["depth"]))


def test_display_formats_decode_to_the_8_bit_image_the_exr_holds_as_floats(client):
    desc = dict(camera=CAMERA, size=SIZE, stages=["final"], desc=SMALL)
    exr = client.render(**desc)["final"]
    png = client.render(format="png", **desc)["final"]
    jpeg = client.render(format="jpeg", **desc)["final"]
    assert png.dtype == np.uint8 and png.shape[:2] == (36, 64)
    # The final stage is sRGB 8-bit: the EXR holds it over 255, the PNG as it is.
    assert np.array_equal(png[..., :3], np.round(exr * 255).astype(np.uint8))
    assert jpeg.shape == (36, 64, 3) and np.abs(jpeg.astype(int) - png[..., :3]).mean() < 12


def test_a_frame_header_is_read_by_its_own_size_and_unknown_formats_stay_bytes():
    def frame(header_size, fmt, payload, extra=b""):
        head = struct.pack("<4sHHQQBBHIIffffIQ", b"BODH", 2, header_size, 41, 7, 9, fmt, 1,
                           64, 36, 1.5, 0.25, 0.5, 2.0, len(payload), 123456)
        return head + extra.ljust(header_size - 64, b"\0") + payload
    names = ["depth", "normals", "shadow_moments", "shadow", "diffuse", "specular",
             "reflection", "composite", "ssao", "final"]
    f = parse_frame(frame(96, 3, b"\x00\x00\x00\x01\x67access-unit", b"newer fields"), names)
    assert (f.stage, f.frame_id, f.input_seq, f.width, f.height) == ("final", 41, 7, 64, 36)
    assert (f.format, f.format_code, f.header_size, f.version) == ("format3", 3, 96, 2)
    assert f.payload == b"\x00\x00\x00\x01\x67access-unit" and f.header[64:76] == b"newer fields"
    assert not f.decodable and f.decode() is None
    assert parse_frame(frame(64, 0, b"jpeg"), names).payload == b"jpeg"
    for broken in (b"BODH" + b"\0" * 10, frame(64, 0, b"")[:-1].replace(b"BODH", b"HDOB"),
                   struct.pack("<4sHH", b"BODH", 1, 48) + b"\0" * 56,
                   struct.pack("<4sHH", b"BODH", 1, 200) + b"\0" * 56):
        with pytest.raises(BodhiError) as e:
            parse_frame(broken, names)
        assert e.value.code == "bad_frame"


def test_a_version_4_header_gives_the_input_path_and_a_version_3_one_too():
    payload = b"jpeg"
    head = struct.pack("<4sHHQQBBHIIffffIQII", b"BODH", 4, 104, 41, 7, 9, 0, 1, 64, 36, 1.5,
                       0.25, 0.5, 2.0, len(payload), 123456, 1, 0)
    path = struct.pack("<7II", 15, 20, 40, 4000, 4100, 4150, 4160, 900)
    f = parse_frame(head + path + payload, [])
    assert f.input_path_us == {"read": 15, "applied": 20, "submitted": 40, "gpu_done": 4000,
                               "encoded": 4100, "queued": 4150, "write_start": 4160}
    assert f.prev_write_us == 900 and f.payload == payload
    none = struct.pack("<7II", *([0xFFFFFFFF] * 7), 0)
    assert parse_frame(head + none + payload, []).input_path_us is None
    v3 = struct.pack("<4sHHQQBBHIIffffIQII", b"BODH", 3, 100, 41, 7, 9, 0, 1, 64, 36, 1.5,
                     0.25, 0.5, 2.0, len(payload), 123456, 1, 0)
    f = parse_frame(v3 + struct.pack("<6II", 20, 40, 4000, 4100, 4150, 4160, 900) + payload, [])
    assert f.input_path_us == {"read": 0, "applied": 20, "submitted": 40, "gpu_done": 4000,
                               "encoded": 4100, "queued": 4150, "write_start": 4160}
    assert f.prev_write_us == 900 and f.payload == payload
    none3 = struct.pack("<6II", *([0xFFFFFFFF] * 6), 0)
    assert parse_frame(v3 + none3 + payload, []).input_path_us is None
    old = struct.pack("<4sHHQQBBHIIffffIQII", b"BODH", 2, 72, 41, 7, 9, 0, 1, 64, 36, 1.5,
                      0.25, 0.5, 2.0, len(payload), 123456, 1, 0)
    f = parse_frame(old + payload, [])
    assert f.input_path_us is None and f.prev_write_us == 0 and f.payload == payload


def test_the_examples_run_at_a_small_size(server, tmp_path):
    token = tmp_path / "token"
    token.write_text(TOKEN + "\n")
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=os.path.join(ROOT, "clients", "python"))
    ex = os.path.join(ROOT, "clients", "python", "examples")
    out = tmp_path / "orbit.npz"
    p = subprocess.run([sys.executable, os.path.join(ex, "orbit.py"), "--url", server,
                        "--token-file", str(token), "--views", "3", "--size", "64x36",
                        "--cheap", "-o", str(out)], env=env, capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "3/3" in p.stderr  # the progress bar's last state
    z = np.load(out)
    assert z["depth"].shape == (3, 36, 64) and z["normals"].shape == (3, 36, 64, 3)
    assert z["eye"].shape == (3, 3) and not np.array_equal(z["depth"][0], z["depth"][1])
    assert z["gpu_ms"].shape == (3, len(z["passes"]))
    p = subprocess.run([sys.executable, os.path.join(ex, "walkthrough.py"), "--url", server,
                        "--token-file", str(token), "--size", "64x36", "--cheap",
                        "--out", str(tmp_path)], env=env, capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    for png in ("depth.png", "pass_times.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_every_path_the_client_calls_is_in_the_openapi_document(client):
    with open(os.path.join(ROOT, "protocol", "openapi.yaml")) as f:
        spec = yaml.safe_load(f)["paths"]
    missing = {path for method, path in ENDPOINTS.values()
               if method.lower() not in spec.get(path, {})}
    assert missing == set()
    assert client.info()["ws_path"] == ENDPOINTS["stream"][1]
