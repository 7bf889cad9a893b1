#!/usr/bin/env bash
# Fuzzing and sanitizers in one clang build (build-fuzz/: ASan + UBSan + libFuzzer coverage).
#   tools/fuzz.sh fuzz [seconds] [target...]
#                                  build fuzz/ and run every fuzz_* target that
#                                  fuzz/CMakeLists.txt registers (or only those named) for
#                                  `seconds` (20) each, starting from fuzz/corpus/<name>/ (glTF:
#                                  plus the assimp test models when installed); crashes land in
#                                  build-fuzz/crashes/<name>/ and fail the run
#   tools/fuzz.sh tests            build the codec, core, protocol and server tests under the
#                                  sanitizers and run them through ctest (not the GL tests: see
#                                  docs/security.md)
#   tools/fuzz.sh all [seconds]    both (what .ci/run does)
# Needs clang (clang-14) and libclang-rt-14-dev (Debian; tools/setup.sh installs them); exits 77
# (ctest: skipped) where either is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=${BODHI_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
JOBS=${BODHI_JOBS:-$(nproc)}
cmd=${1:-all}
SECONDS_EACH=${2:-${BODHI_FUZZ_SECONDS:-20}}
shift $(($# < 2 ? $# : 2))
ONLY=("$@")

CXX=$(command -v clang++-14 || command -v clang++ || true)
CC=$(command -v clang-14 || command -v clang || true)
if [ -z "$CXX" ] || [ -z "$CC" ]; then echo "fuzz: no clang: skipped"; exit 77; fi
if ! echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long){return 0;}' |
    "$CXX" -x c++ -fsanitize=fuzzer -o /dev/null - 2>/dev/null; then
  echo "fuzz: clang has no libFuzzer (libclang-rt-14-dev): skipped"; exit 77
fi

configure() {
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER="$CC" -DCMAKE_CXX_COMPILER="$CXX" \
    -DBODHI_SANITIZE=ON -DBODHI_FUZZ=ON -DBODHI_WERROR=OFF \
    -DBODHI_ASSET_DIR="${BODHI_ASSETS:-$ROOT/build-assets}" >/dev/null
}

# Leaks are reported at exit; UB aborts; a report is a failure.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

fuzz() {
  configure
  local targets
  if [ ${#ONLY[@]} -gt 0 ]; then
    targets="${ONLY[*]}"
  else
    targets=$(sed -n 's/^add_fuzzer(\(fuzz_[A-Za-z0-9_]*\).*/\1/p' fuzz/CMakeLists.txt)
  fi
  # shellcheck disable=SC2086
  cmake --build "$BUILD" -j "$JOBS" --target $targets
  local failed=0
  for t in $targets; do
    local name=${t#fuzz_}
    local corpus="$BUILD/corpus/$name" crashes="$BUILD/crashes/$name"
    mkdir -p "$corpus" "$crashes"
    local seeds=("fuzz/corpus/$name")
    # The loader also starts from the assimp glTF2 test models (the small ones: -max_len).
    if [ "$name" = gltf ] && [ -d /usr/share/assimp/models/glTF2 ]; then
      local extra="$BUILD/seeds/gltf"
      if [ ! -d "$extra" ]; then
        mkdir -p "$extra"
        local n=0
        while read -r f; do
          n=$((n + 1))
          cp "$f" "$extra/assimp_${n}_$(basename "$f")"
        done < <(find /usr/share/assimp/models/glTF2 \( -name '*.gltf' -o -name '*.glb' \) \
                   -size -64k | sort)
      fi
      seeds+=("$extra")
    fi
    # New inputs go to the build tree; the checked-in seeds are read only. -timeout: one input
    # over 10 s is a hang; -rss_limit_mb: an allocation bomb is a failure.
    echo "fuzz: $t for ${SECONDS_EACH}s"
    if ! "$BUILD/fuzz/$t" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=3072 \
        -max_len=65536 -print_final_stats=1 -artifact_prefix="$crashes/" \
        "$corpus" "${seeds[@]}" >"$BUILD/fuzz-$name.log" 2>&1; then
      echo "fuzz: $t FAILED (log: $BUILD/fuzz-$name.log, inputs: $crashes)"
      tail -40 "$BUILD/fuzz-$name.log"
      failed=1
    else
      grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$BUILD/fuzz-$name.log" | tr '\n' ' '
      echo
    fi
  done
  return $failed
}

tests() {
  configure
  # Not the load tester: its client is C++20 coroutines over Boost.Asio, which clang 14 cannot
  # build against Debian 12's libstdc++ (no std::coroutine_traits for it); GCC builds it as usual.
  cmake --build "$BUILD" -j "$JOBS" --target bodhi_codec_tests bodhi_core_tests bodhi_protocol_tests \
    bodhi_server_tests
  # Timing tests compare frame rates: sanitizers slow everything, so they are left out here.
  local suites='Codec|Protocol|Knobs|Rest|Stream|Serve|AutoQuality|EncodePool|FrameCache|SceneApi'
  suites+='|SceneLimitFlags|Validate'
  suites+='|Auth|Origin|Static|Limits|Fault|Drain|SessionPrefix'
  (cd "$BUILD" && ctest --output-on-failure -j "${BODHI_TEST_JOBS:-2}" -LE timing -R "^($suites)")
}

case "$cmd" in
  fuzz) fuzz ;;
  tests) tests ;;
  all) tests; fuzz ;;
  *) echo "usage: tools/fuzz.sh fuzz [seconds] [target...] | tests | all [seconds]" >&2; exit 2 ;;
esac
