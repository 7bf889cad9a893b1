#!/usr/bin/env bash
# Bundles the built `bodhi` binary with the shared libraries a bare Ubuntu 24.04 GPU image lacks,
# plus the default assets, into dist/ (run it there as dist/run.sh render ...).
# GL, EGL and glvnd are left out on purpose: the GPU machine's NVIDIA driver provides them.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BODHI_BUILD_DIR:-build}
OUT=${1:-dist}
rm -rf "$OUT"
mkdir -p "$OUT/lib" "$OUT/assets"
cp "$BUILD/app/bodhi" "$OUT/"
strip --strip-debug "$OUT/bodhi"  # debug info is most of its size; 64 MiB may travel
[ -d web-client/dist ] && cp -r web-client/dist "$OUT/web"
# Everything ldd resolves, minus the C runtime, the compiler runtime and the GL stack (glvnd
# and the driver's). libavcodec's own needs (libva, libX11, libxcb, libdrm: it links them for
# decoders Bodhi does not use) come along: the GPU image has none of them.
ldd "$BUILD/app/bodhi" | awk '/=> \//{print $3}' | while read -r lib; do
  case "$(basename "$lib")" in
    libc.so*|libm.so*|libpthread.so*|libdl.so*|librt.so*|ld-linux*|libstdc++.so*|libgcc_s.so*) ;;
    libGL*|libEGL*|libOpenGL*|libGLX*|libGLdispatch*|libgbm*) ;;
    *) cp -L "$lib" "$OUT/lib/" ;;
  esac
done
# BODHI_BUNDLE_NETNS=1: tc and ip (iproute2) and unshare with their libraries, for the slow-link
# measurement in a network namespace on an image without them (tools/gpu_video.sh).
if [ -n "${BODHI_BUNDLE_NETNS:-}" ]; then
  mkdir -p "$OUT/bin"
  for tool in /usr/sbin/tc /usr/sbin/ip /usr/bin/unshare; do
    cp -L "$tool" "$OUT/bin/"
    ldd "$tool" | awk '/=> \//{print $3}' | while read -r lib; do
      case "$(basename "$lib")" in libc.so*|libm.so*|libpthread.so*|libdl.so*|ld-linux*) ;; *) cp -Ln "$lib" "$OUT/lib/" ;; esac
    done
  done
fi
for extra in ${BODHI_BUNDLE_EXTRA:-}; do cp -L "$extra" "$OUT/lib/"; done
# BODHI_BUNDLE_NGINX=1: nginx (bin/nginx) and its libraries, plus deploy/, for
# deploy/run-local.sh on an image without nginx: BODHI_NGINX=dist/bin/nginx, LD_LIBRARY_PATH=dist/lib.
if [ -n "${BODHI_BUNDLE_NGINX:-}" ]; then
  mkdir -p "$OUT/bin" && cp -L "$(command -v nginx || echo /usr/sbin/nginx)" "$OUT/bin/nginx"
  ldd "$OUT/bin/nginx" | awk '/=> \//{print $3}' | while read -r lib; do
    case "$(basename "$lib")" in libc.so*|libm.so*|libpthread.so*|libdl.so*|ld-linux*) ;; *) cp -Ln "$lib" "$OUT/lib/" ;; esac
  done
  cp -r deploy "$OUT/deploy"
fi
strip --strip-unneeded "$OUT"/lib/*.so* 2>/dev/null || true
# -L: an asset folder of links (a subset of build-assets) travels as the files themselves.
cp -rL "${BODHI_ASSETS:-build-assets}/." "$OUT/assets/"
cat > "$OUT/run.sh" <<'RUN'
#!/usr/bin/env bash
here=$(cd "$(dirname "$0")" && pwd)
export LD_LIBRARY_PATH="$here/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export BODHI_ASSETS="${BODHI_ASSETS:-$here/assets}"
exec "$here/bodhi" "$@"
RUN
chmod +x "$OUT/run.sh"
du -sh "$OUT"
# BODHI_BUNDLE_TAR=1: also dist.tgz beside it (the device machine takes at most 64 MiB of files;
# the bundle with both dragon scenes is larger unpacked). There: tar xzf dist.tgz.
if [ -n "${BODHI_BUNDLE_TAR:-}" ]; then
  tar czf "$OUT.tgz" "$OUT"
  du -sh "$OUT.tgz"
fi
