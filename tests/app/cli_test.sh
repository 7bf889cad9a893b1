#!/usr/bin/env bash
# The command line of every subcommand: one library (CLI11), --flag=value and --flag value,
# --version from CMake's project(VERSION), `bodhi help [cmd]`, exit 2 for usage errors, the knob
# flags with their ranges from core/Knobs.h, environment variables named in the help.
# No frame is rendered: every case fails before the renderer starts.
set -u
bodhi=$1
version=$2
fail=0
check() {  # check NAME WANT_RC PATTERN -- ARGS...
    local name=$1 want=$2 pattern=$3
    shift 4
    local out rc
    out=$("$bodhi" "$@" 2>&1)
    rc=$?
    if [[ $rc != "$want" ]] || ! grep -qE -- "$pattern" <<<"$out"; then
        echo "FAIL $name: rc $rc (want $want), output:"; echo "$out" | head -20; fail=1
    else
        echo "ok   $name"
    fi
}
check version 0 "^bodhi $version\$" -- --version
check no-command 2 "Subcommands:" --
check help-lists-commands 0 "render.*serve|quality" -- help
check help-render-lists-knobs 0 "--shadow-map-size N.*\[64, 8192\]" -- help render
check help-equals-dash-help 0 "--ssao-method" -- render --help
check help-unknown 2 "no command 'nope'" -- help nope
check unknown-command 2 "usage: bodhi" -- nope
for cmd in render bench serve loadtest reference quality compare; do
    check "$cmd-bad-flag" 2 "usage: bodhi $cmd" -- "$cmd" --no-such-flag
done
check render-fov-range-equals 2 "camera.fov_deg: must be in \(1, 170\)" -- render --fov=200
check render-fov-range-space 2 "camera.fov_deg: must be in \(1, 170\)" -- render --fov 200
check render-size-equals 2 "width: must be an integer in \[16, 8192\]" -- render --size=8x8
check reference-size 2 "height: must be an integer in \[16, 8192\]" -- reference --size 32x9000
check quality-size 2 "width" -- quality --size=1x32
check quality-sizes-range 2 "height: must be an integer in \[16, 8192\]" \
    -- quality --sizes 320x180,64x8
check quality-sizes-form 2 "'640' is not WxH" -- quality --sizes 320x180,640
check quality-sizes-help 0 "--sizes WxH\[,WxH..\]" -- quality --help
check compare-needs-two-images 2 "test is required" -- compare "$bodhi"
check compare-ppd-range 2 "--ppd" -- compare "$bodhi" "$bodhi" --ppd 0
check compare-not-an-image 1 "not a PNG or JPEG file" -- compare "$bodhi" "$bodhi"
check bench-sizes-form 2 "'1280by720' is not WxH" -- bench --sizes 1280by720
check render-knob 2 "quality.ssao_samples \(--ssao-samples\): must be an integer in \[1, 64\]" \
    -- render --ssao-samples=65
check render-enum 2 "ssao-method" -- render --ssao-method=nope
check serve-env-named 0 "BODHI_PORT" -- serve --help
check render-env-named 0 "BODHI_ASSETS" -- help render
check serve-bad-value 2 "--port" -- serve --port=70000
check loadtest-bad-value 2 "--sessions" -- loadtest --sessions -3
exit $fail
