#!/usr/bin/env bash
# Builds a libFuzzer target with clang (ASan + UBSan) in its own build folder and runs it for a
# bounded time over its seed corpus. Exit 77 (ctest: skipped) when clang or libFuzzer is missing.
#   tools/fuzz.sh [seconds=30] [target=fuzz_gltf]
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUDGET=${1:-30}
TARGET=${2:-fuzz_gltf}
BUILD=${BODHI_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
CXX=$(command -v clang++ || command -v clang++-14 || true)
CC=$(command -v clang || command -v clang-14 || true)
if [ -z "$CXX" ] || [ -z "$CC" ]; then echo "fuzz: no clang: skipped"; exit 77; fi
if ! echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long){return 0;}' |
    "$CXX" -x c++ -fsanitize=fuzzer -o /dev/null - 2>/dev/null; then
  echo "fuzz: clang has no libFuzzer (libclang-rt-14-dev): skipped"; exit 77
fi
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER="$CC" \
  -DCMAKE_CXX_COMPILER="$CXX" -DBODHI_FUZZ=ON -DBODHI_BUILD_TESTS=OFF >/dev/null
cmake --build "$BUILD" --target "$TARGET"

# Seeds: the checked-in corpus plus, for glTF, the assimp test models when installed.
CORPUS=$(mktemp -d)
trap 'rm -rf "$CORPUS"' EXIT
seed=${TARGET#fuzz_}
[ -d "fuzz/${seed}_corpus" ] && cp "fuzz/${seed}_corpus/"* "$CORPUS/"
if [ "$seed" = gltf ] && [ -d /usr/share/assimp/models/glTF2 ]; then
  n=0
  find /usr/share/assimp/models/glTF2 \( -name '*.gltf' -o -name '*.glb' \) -size -64k | sort |
    while read -r f; do n=$((n + 1)); cp "$f" "$CORPUS/assimp_${n}_$(basename "$f")"; done
fi
# -timeout: one input over 10 s is a hang; -rss_limit_mb: an allocation bomb is a failure.
"$BUILD/fuzz/$TARGET" -max_total_time="$BUDGET" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$BUILD/$TARGET-" "$CORPUS"
