#!/usr/bin/env bash
# The .deb as a user gets it: `cpack -G DEB` packs the already-built tree (no rebuild), dpkg-deb -x
# installs it into a scratch root, and the installed binary must run from there with no flag and
# no environment pointing back at the build: --version, a render (assets from
# <root>/usr/share/bodhi/assets), `serve` answering a frame and the web client from
# <root>/usr/share/bodhi, quality=auto's table from there too. Then the packaged systemd unit
# passes `systemd-analyze verify`.
#   tests/package_test.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
root_src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bodhi-pkg.XXXXXX")
server_pid=
cleanup() {
    [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL $*" >&2; exit 1; }
pass() { echo "PASS $*"; }

(cd "$build" && cpack -G DEB -B "$tmp/pkg" >"$tmp/cpack.log" 2>&1) ||
    { cat "$tmp/cpack.log"; fail "cpack"; }
deb=$(ls "$tmp"/pkg/bodhi_*.deb)
pass "cpack made $(basename "$deb") ($(du -h "$deb" | cut -f1))"
dpkg-deb -f "$deb" Depends | grep -q libturbojpeg || fail "Depends lists the shared libraries"
pass "Depends: $(dpkg-deb -f "$deb" Depends | cut -c1-80)..."
dpkg-deb -x "$deb" "$tmp/root"
bin=$tmp/root/usr/bin/bodhi
share=$tmp/root/usr/share/bodhi
for f in assets/default.glb assets/skies web/index.html auto_default.json openapi.yaml; do
    [ -e "$share/$f" ] || fail "the package holds share/bodhi/$f"
done
pass "the package holds the assets, the web client, the auto table and the spec"

# Nothing may lead back to the build tree: no BODHI_* variables, and run from elsewhere.
clean_env=(env -u BODHI_ASSETS -u BODHI_DATA_DIR -u BODHI_WEB_ROOT -u BODHI_AUTO_QUALITY)
cd "$tmp"
version=$("${clean_env[@]}" "$bin" --version)
[[ $version =~ ^bodhi\ [0-9]+\.[0-9]+\.[0-9]+$ ]] || fail "--version printed '$version'"
pass "installed binary: $version"

"${clean_env[@]}" "$bin" render --size 64x36 -o "$tmp/frame.png" >"$tmp/render.log" 2>&1 ||
    { cat "$tmp/render.log"; fail "installed render"; }
[ -s "$tmp/frame.png" ] || fail "render wrote no frame"
pass "installed render wrote frame.png"

"${clean_env[@]}" "$bin" serve --port 0 --session-idle 10 >"$tmp/serve.log" 2>&1 &
server_pid=$!
url=
for _ in $(seq 1 300); do
    url=$(sed -n 's/^bodhi serve: listening on \(http:[^ ]*\).*/\1/p' "$tmp/serve.log")
    [ -n "$url" ] && break
    kill -0 "$server_pid" 2>/dev/null || { cat "$tmp/serve.log"; fail "serve exited"; }
    sleep 0.1
done
[ -n "$url" ] || { cat "$tmp/serve.log"; fail "serve did not start"; }
code=$(curl -s -o "$tmp/served.jpg" -w '%{http_code} %{content_type}' \
    -d '{"width":64,"height":36}' "$url/api/v1/render")
[ "$code" = "200 image/jpeg" ] && [ -s "$tmp/served.jpg" ] || fail "served frame: $code"
pass "installed serve rendered a frame ($code)"
curl -s -o "$tmp/index.html" "$url/"
cmp -s "$tmp/index.html" "$share/web/index.html" || fail "GET / is the packaged web client"
pass "GET / serves the packaged web client"
source=$(curl -s "$url/api/v1/info" | python3 -c 'import json,sys; print(json.load(sys.stdin)["auto_quality"]["source"])')
[[ $source == "$share/"* ]] || fail "quality=auto table from the package, not '$source'"
pass "quality=auto table from $source"
kill "$server_pid"
wait "$server_pid" || true
server_pid=

# The unit as packaged; a template is verified through one instance of it.
unit=$tmp/root/usr/lib/systemd/system/bodhi@.service
[ -f "$unit" ] || fail "the package holds the systemd unit"
mkdir -p "$tmp/units"
cp "$unit" "$tmp/units/bodhi@0.service"
# ExecStart's /usr/bin/bodhi: verify looks the binary up, so point it at the installed one.
sed -i "s|ExecStart=/usr/bin/bodhi|ExecStart=$bin|" "$tmp/units/bodhi@0.service"
SYSTEMD_LOG_LEVEL=notice systemd-analyze verify --man=no "$tmp/units/bodhi@0.service" \
    >"$tmp/verify.log" 2>&1 || { cat "$tmp/verify.log"; fail "systemd-analyze verify"; }
if grep -v "^$" "$tmp/verify.log" | grep -qv "Failed to \(connect\|open\)"; then
    cat "$tmp/verify.log"; fail "systemd-analyze verify printed warnings"
fi
pass "systemd-analyze verify bodhi@.service"
echo "package test passed"
