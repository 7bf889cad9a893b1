#!/usr/bin/env bash
# The layering rules the style guide states, checked on the source tree:
#  - raw OpenGL calls (gl[A-Z]...() in C++) only in renderer/gl/;
#  - the server, the core, the protocol and the load tester never include GL or EGL;
#  - the renderer, the core and the protocol never include HTTP (Boost.Beast / httplib);
#  - the core includes neither JSON (nlohmann) nor the protocol: the wire forms build on it;
#  - source comments cite no issue numbers (a hash or the word "issue" before a number):
#    history goes in commit messages;
#  - no C++ function outside the tests is longer than 80 lines (tests/function_lengths.py counts
#    braces), except the known ones listed below, each with the reason it is still long;
#  - names retired because they misled (a flag, a folder) do not come back; the dated run logs
#    under docs/bench/ keep them as they were run.
# Prints every breach and exits 1 if there is one.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root"
bad=0
report() { [ -n "$2" ] && { echo "$1:"; echo "$2"; bad=1; }; }
report "raw GL calls outside renderer/gl" \
    "$(grep -rnE '\bgl[A-Z][A-Za-z0-9]*\(' --include='*.cpp' --include='*.h' \
        renderer app server core protocol accuracy loadtest codec 2>/dev/null | grep -v '^renderer/gl/')"
report "GL/EGL included outside the renderer" \
    "$(grep -rnE '#include [<"](GL|EGL|epoxy)/|renderer/gl/' --include='*.cpp' --include='*.h' \
        server core protocol loadtest 2>/dev/null)"
report "HTTP included by the renderer, the core or the protocol" \
    "$(grep -rnE '#include [<"](boost/beast|httplib)' --include='*.cpp' --include='*.h' \
        renderer core protocol 2>/dev/null)"
report "JSON or the protocol included by the core" \
    "$(grep -rnE '#include [<"](nlohmann/|protocol/)' --include='*.cpp' --include='*.h' \
        core 2>/dev/null)"
report "issue numbers in source comments" \
    "$(grep -rnE --include='*.cpp' --include='*.h' --include='*.glsl' --include='*.comp' \
        --include='*.vert' --include='*.frag' --include='*.js' --include='*.mjs' --include='*.py' \
        --include='*.sh' --include='CMakeLists.txt' --include='*.cmake' \
        '(//|/\*|^\s*\*|#).*(\b[Ii]ssues? #?[0-9]+\b|[ (]#[0-9]{1,4}([^0-9A-Za-z]|$))' \
        renderer app server core protocol accuracy loadtest codec tools tests fuzz web-client/src \
        CMakeLists.txt 2>/dev/null)"

# retired PATTERN NOW: a breach for every use of PATTERN (an ERE) outside docs/bench/.
retired() {
    report "retired name '$1' (now $2)" \
        "$(grep -rnIE --exclude-dir=bench --exclude-dir=node_modules --exclude=layers_check.sh -- "$1" \
            README.md docs renderer app server core protocol accuracy loadtest codec tools tests fuzz \
            clients web-client/src web-client/README.md cmake CMakeLists.txt .ci 2>/dev/null)"
}
retired '--fragment\b' '--no-compute-passes'
retired 'tests/unit/|bodhi_unit_tests' 'tests/codec/, bodhi_codec_tests'
retired 'renderer/shaders\b' 'renderer/gpu/'
retired 'setDataDir' 'core::dataDir(chosen), passed to each user'
retired 'protocol/(FrameDesc|FrameImage|FrameRenderer|Stage|Knobs|SceneLimits|AutoQualityTable|Paths|Version)\.' \
    'core/ (protocol/ holds the wire forms: Json, Stream, Schema, AutoQualityJson)'
retired 'protocol::(FrameDesc|FrameImage|FrameRenderer|Stage|Quality|QualityKnob|FieldRange|field|kQualityKnobs|SceneLimits|AutoQualityTable|ValidationError|validate|isValidName|dataDir|dataPath)\b' \
    'core::, the domain types and policies'

# Functions over the bound today, as "file name": each should shrink off this list.
known_long=(
    "accuracy/Evaluation.cpp Evaluator::Evaluator"   # builds the reference scene, sky and truths in order
    "accuracy/QualityRun.cpp runQuality"             # the quality sweep's set-up, loop and report
    "accuracy/ReferenceRun.cpp runReference"         # the path-traced reference's set-up, trace and output
    "app/QualityCommand.cpp addQualityCommand"       # CLI11 declarations, one per flag
    "app/VideoCommand.cpp runVideo"                  # orbit, encoder, muxing and stats in one loop
    "loadtest/Loadtest.cpp loadtestFlags"            # CLI11 declarations, one per flag
    "loadtest/Loadtest.cpp run"                      # the run's phases (warm-up, steps, drain) in one
    "loadtest/Loadtest.cpp printTable"               # one column after another of the result table
    "loadtest/Loadtest.cpp toJson"                   # one field after another of the report
    "loadtest/Run.cpp wsSessionBody"                 # a session's connect, stream and stats loop
    "loadtest/Run.cpp restWorker"                    # the REST hammer's request loop
    "loadtest/Run.cpp runWorkers"                    # the workers' start, pacing and join
    "loadtest/Run.cpp wsReader"                      # a session's frame reader: header fields, latency marks and the server split
    "renderer/FrameSetup.cpp fitShadowToView"        # the light-space fit, step by step
    "renderer/FrameSetup.cpp makeFrameSetup"         # every per-frame uniform, in block order
    "renderer/Renderer.cpp Renderer::Impl::submit"   # the frame's submission path, pass table apart
    "renderer/SceneGpu.cpp SceneGpu::SceneGpu"       # uploads each scene buffer and texture in turn
    "renderer/scene/GltfWriter.cpp saveGltf"         # writes the glTF document field by field
    "server/Api.cpp Api::route"                      # the route table
    "server/Metrics.cpp Metrics::prometheus"         # one metric family after another
    "server/ServerConfig.cpp serveOptions"           # CLI11 declarations, one per flag
    "tools/irradiance_methods.cpp main"              # a one-off comparison tool's sequence
    "tools/make_default_scene.cpp main"              # the default scene's construction, in order
)
long=$(find renderer app server core protocol accuracy loadtest codec tools -name '*.cpp' -o -name '*.h' \
        2>/dev/null | sort | xargs python3 tests/function_lengths.py 80)
for k in "${known_long[@]}"; do
    long=$(printf '%s\n' "$long" | grep -vE "^${k%% *}:[0-9]+: ${k#* } \(" || true)
done
report "functions over 80 lines (split them, or list them in tests/layers_check.sh with a reason)" \
    "$long"

[ "$bad" = 0 ] && echo "layers: clean"
exit "$bad"
