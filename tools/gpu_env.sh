# Sourced by the GPU-machine scripts (tools/gpu_*.sh, tools/loadtest_gpu.sh): unpacks the glvnd
# libraries carried in .gl/ (a bare GPU image has none) and points EGL at NVIDIA's vendor file
# where it exists.
if [ -d .gl ] && ls .gl/*.deb > /dev/null 2>&1; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi
export __EGL_VENDOR_LIBRARY_FILENAMES=${__EGL_VENDOR_LIBRARY_FILENAMES:-/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json}
[ -f "$__EGL_VENDOR_LIBRARY_FILENAMES" ] || unset __EGL_VENDOR_LIBRARY_FILENAMES
