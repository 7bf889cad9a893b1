#pragma once
// Headless OpenGL 4.5 core through EGL's device platform (EGL_EXT_platform_device): no display, no
// surface. The only file in the project that includes EGL is EglContext.cpp.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace bodhi::gl {

struct EglError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct EglDeviceInfo {
    int index = 0;
    std::string extensions;
    bool software = false;  ///< EGL_MESA_device_software (llvmpipe)
    std::string drmFile;    ///< EGL_DRM_DEVICE_FILE_EXT when known
};

class EglContext {
public:
    /// gpuIndex < 0: the first hardware device, else the software one. Throws EglError with one line
    /// listing what was tried when no device gives a 4.5 core context.
    explicit EglContext(int gpuIndex = -1, bool debug = true);
    ~EglContext();
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    /// Makes the context current on the calling thread (the constructor already did, once).
    void makeCurrent();
    const EglDeviceInfo& device() const { return mDevice; }
    std::string describe() const;  ///< "device N (software|hardware): <extensions>"

    static std::vector<EglDeviceInfo> listDevices();

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
    EglDeviceInfo mDevice;
};

}  // namespace bodhi::gl
