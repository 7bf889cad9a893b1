#include "renderer/gl/EglContext.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <sstream>

namespace bodhi::gl {
namespace {

template <typename F>
F loadProc(const char* name) {
    auto p = reinterpret_cast<F>(eglGetProcAddress(name));
    if (!p) throw EglError(std::string("EGL entry point missing: ") + name);
    return p;
}

struct DeviceApi {
    PFNEGLQUERYDEVICESEXTPROC queryDevices =
        loadProc<PFNEGLQUERYDEVICESEXTPROC>("eglQueryDevicesEXT");
    PFNEGLQUERYDEVICESTRINGEXTPROC queryDeviceString =
        loadProc<PFNEGLQUERYDEVICESTRINGEXTPROC>("eglQueryDeviceStringEXT");
    PFNEGLGETPLATFORMDISPLAYEXTPROC getPlatformDisplay =
        loadProc<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
};

std::vector<EGLDeviceEXT> queryDevices(const DeviceApi& api) {
    EGLint n = 0;
    if (!api.queryDevices(0, nullptr, &n) || n <= 0) return {};
    std::vector<EGLDeviceEXT> devs(static_cast<std::size_t>(n));
    api.queryDevices(n, devs.data(), &n);
    devs.resize(static_cast<std::size_t>(n));
    return devs;
}

EglDeviceInfo describeDevice(const DeviceApi& api, EGLDeviceEXT dev, int index) {
    EglDeviceInfo info;
    info.index = index;
    const char* ext = api.queryDeviceString(dev, EGL_EXTENSIONS);
    info.extensions = ext ? ext : "";
    info.software = info.extensions.find("EGL_MESA_device_software") != std::string::npos;
    if (info.extensions.find("EGL_EXT_device_drm") != std::string::npos) {
        const char* f = api.queryDeviceString(dev, EGL_DRM_DEVICE_FILE_EXT);
        if (f) info.drmFile = f;
    }
    return info;
}

std::string eglErrorName(EGLint e) {
    switch (e) {
#define BODHI_EGL_ERROR(name) \
    case name:                \
        return #name;
        BODHI_EGL_ERROR(EGL_SUCCESS)
        BODHI_EGL_ERROR(EGL_NOT_INITIALIZED)
        BODHI_EGL_ERROR(EGL_BAD_ACCESS)
        BODHI_EGL_ERROR(EGL_BAD_ALLOC)
        BODHI_EGL_ERROR(EGL_BAD_ATTRIBUTE)
        BODHI_EGL_ERROR(EGL_BAD_CONFIG)
        BODHI_EGL_ERROR(EGL_BAD_CONTEXT)
        BODHI_EGL_ERROR(EGL_BAD_CURRENT_SURFACE)
        BODHI_EGL_ERROR(EGL_BAD_DISPLAY)
        BODHI_EGL_ERROR(EGL_BAD_MATCH)
        BODHI_EGL_ERROR(EGL_BAD_NATIVE_PIXMAP)
        BODHI_EGL_ERROR(EGL_BAD_NATIVE_WINDOW)
        BODHI_EGL_ERROR(EGL_BAD_PARAMETER)
        BODHI_EGL_ERROR(EGL_BAD_SURFACE)
        BODHI_EGL_ERROR(EGL_CONTEXT_LOST)
#undef BODHI_EGL_ERROR
    }
    std::ostringstream s;
    s << "EGL error 0x" << std::hex << e;
    return s.str();
}

}  // namespace

struct EglContext::Impl {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
};

std::vector<EglDeviceInfo> EglContext::listDevices() {
    DeviceApi api;
    auto devs = queryDevices(api);
    std::vector<EglDeviceInfo> out;
    for (std::size_t i = 0; i < devs.size(); ++i)
        out.push_back(describeDevice(api, devs[i], static_cast<int>(i)));
    return out;
}

EglContext::EglContext(int gpuIndex, bool debug) : mImpl(std::make_unique<Impl>()) {
    DeviceApi api;
    auto devs = queryDevices(api);
    if (devs.empty()) throw EglError("EGL: eglQueryDevicesEXT found no devices");

    std::vector<int> order;
    if (gpuIndex >= 0) {
        if (gpuIndex >= static_cast<int>(devs.size()))
            throw EglError("EGL: --gpu " + std::to_string(gpuIndex) + " but only " +
                           std::to_string(devs.size()) + " device(s) exist");
        order.push_back(gpuIndex);
    } else {
        // Hardware first, in enumeration order; software (llvmpipe) last.
        for (int pass = 0; pass < 2; ++pass)
            for (std::size_t i = 0; i < devs.size(); ++i)
                if (describeDevice(api, devs[i], 0).software == (pass == 1))
                    order.push_back(static_cast<int>(i));
    }

    std::string tried;
    for (int idx : order) {
        EglDeviceInfo info = describeDevice(api, devs[static_cast<std::size_t>(idx)], idx);
        std::string what = "device " + std::to_string(idx) + (info.software ? " (software)" : "");
        EGLDisplay dpy = api.getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devs[idx], nullptr);
        EGLint major = 0, minor = 0;
        if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, &major, &minor)) {
            tried += (tried.empty() ? "" : "; ") + what + ": eglInitialize failed (" +
                     eglErrorName(eglGetError()) + ")";
            continue;
        }
        if (!eglBindAPI(EGL_OPENGL_API)) {
            tried += (tried.empty() ? "" : "; ") + what + ": no desktop OpenGL API";
            eglTerminate(dpy);
            continue;
        }
        const EGLint cfgAttr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0,
                                  EGL_NONE};
        EGLConfig cfg = nullptr;
        EGLint numCfg = 0;
        const bool haveCfg = eglChooseConfig(dpy, cfgAttr, &cfg, 1, &numCfg) && numCfg > 0;
        const EGLint ctxAttr[] = {EGL_CONTEXT_MAJOR_VERSION,
                                  4,
                                  EGL_CONTEXT_MINOR_VERSION,
                                  5,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                  EGL_CONTEXT_OPENGL_DEBUG,
                                  debug ? EGL_TRUE : EGL_FALSE,
                                  EGL_NONE};
        // Without a config, EGL_KHR_no_config_context lets the context exist anyway.
        EGLContext ctx =
            eglCreateContext(dpy, haveCfg ? cfg : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, ctxAttr);
        if (ctx == EGL_NO_CONTEXT) {
            tried += (tried.empty() ? "" : "; ") + what + ": no OpenGL 4.5 core context (" +
                     eglErrorName(eglGetError()) + ")";
            eglTerminate(dpy);
            continue;
        }
        if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
            tried += (tried.empty() ? "" : "; ") + what + ": surfaceless eglMakeCurrent failed (" +
                     eglErrorName(eglGetError()) + ")";
            eglDestroyContext(dpy, ctx);
            eglTerminate(dpy);
            continue;
        }
        mImpl->display = dpy;
        mImpl->context = ctx;
        mDevice = info;
        return;
    }
    throw EglError("EGL: no device could make an OpenGL 4.5 core context; tried " + tried);
}

EglContext::~EglContext() {
    if (mImpl->display != EGL_NO_DISPLAY) {
        eglMakeCurrent(mImpl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (mImpl->context != EGL_NO_CONTEXT) eglDestroyContext(mImpl->display, mImpl->context);
        eglTerminate(mImpl->display);
    }
}

void EglContext::makeCurrent() {
    if (!eglMakeCurrent(mImpl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, mImpl->context))
        throw EglError("eglMakeCurrent failed (" + eglErrorName(eglGetError()) + ")");
}

std::string EglContext::describe() const {
    return "EGL device " + std::to_string(mDevice.index) +
           (mDevice.software ? " (software)" : " (hardware)") +
           (mDevice.drmFile.empty() ? "" : " " + mDevice.drmFile) + ": " + mDevice.extensions;
}

}  // namespace bodhi::gl
