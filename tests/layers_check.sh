#!/usr/bin/env bash
# The layering rules the style guide states, checked on the source tree:
#  - raw OpenGL calls (gl[A-Z]...() in C++) only in renderer/gl/;
#  - the server, the protocol and the load tester never include GL or EGL;
#  - the renderer and the protocol never include HTTP (Boost.Beast / httplib).
# Prints every breach and exits 1 if there is one.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root"
bad=0
report() { [ -n "$2" ] && { echo "$1:"; echo "$2"; bad=1; }; }
report "raw GL calls outside renderer/gl" \
    "$(grep -rnE '\bgl[A-Z][A-Za-z0-9]*\(' --include='*.cpp' --include='*.h' \
        renderer app server protocol accuracy loadtest codec 2>/dev/null | grep -v '^renderer/gl/')"
report "GL/EGL included outside the renderer" \
    "$(grep -rnE '#include [<"](GL|EGL|epoxy)/|renderer/gl/' --include='*.cpp' --include='*.h' \
        server protocol loadtest 2>/dev/null)"
report "HTTP included by the renderer or the protocol" \
    "$(grep -rnE '#include [<"](boost/beast|httplib)' --include='*.cpp' --include='*.h' \
        renderer protocol 2>/dev/null)"
[ "$bad" = 0 ] && echo "layers: clean"
exit "$bad"
