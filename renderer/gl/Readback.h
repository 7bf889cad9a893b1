#pragma once
// Reading the GPU's results on the CPU: buffers the CPU maps while the GPU keeps running, fences
// that say when a frame's copies have landed, the queued RGBA8 copy every streamed stage takes,
// and the synchronous float read that EXR output uses.
#include <cstdint>
#include <utility>

#include "renderer/gl/Gl.h"

namespace bodhi::gl {

/// A buffer the CPU reads while the GPU keeps running: immutable storage, persistently and
/// coherently mapped for reading, in host memory where the driver allows (CLIENT_STORAGE).
/// Read data() only after a Fence issued behind the GPU's writes has signalled.
class ReadbackBuffer {
public:
    ReadbackBuffer() = default;
    static ReadbackBuffer create(std::size_t bytes);
    GLuint get() const { return mBuffer.get(); }
    std::size_t size() const { return mBuffer.size(); }
    const std::uint8_t* data() const { return mData; }
    explicit operator bool() const { return static_cast<bool>(mBuffer); }

private:
    Buffer mBuffer;
    const std::uint8_t* mData = nullptr;  ///< unmapped when the buffer is deleted
};

/// A GL fence sync object (move-only).
class Fence {
public:
    Fence() = default;
    /// Inserts a fence behind every command issued so far and flushes it to the GPU.
    static Fence insert();
    ~Fence() { reset(); }
    Fence(Fence&& o) noexcept : mSync(std::exchange(o.mSync, nullptr)) {}
    Fence& operator=(Fence&& o) noexcept {
        if (this != &o) {
            reset();
            mSync = std::exchange(o.mSync, nullptr);
        }
        return *this;
    }
    Fence(const Fence&) = delete;
    Fence& operator=(const Fence&) = delete;
    /// Whether the GPU passed the fence, waiting at most `timeoutNs` (0: just look).
    bool wait(std::uint64_t timeoutNs = 0) const;
    void reset();
    explicit operator bool() const { return mSync != nullptr; }

private:
    GLsync mSync = nullptr;
};

/// Queues a copy of an RGBA8 texture (level 0) into `dst` at `offset` (tightly packed rows, as
/// stored): the transfer runs on the GPU's timeline, nothing waits for it here.
void readPixelsAsync(const Framebuffer& fbo, const Texture& tex, const ReadbackBuffer& dst,
                     std::size_t offset);

/// Reads level 0 of `tex` as `format`/`type` into `dst` now (waits for the GPU): for
/// inspection output (EXR), not for streaming.
void readTexture(const Texture& tex, GLenum format, GLenum type, void* dst, std::size_t bytes);

/// Binds a readback buffer as shader storage (a compute pass writes straight into it).
void bindStorage(int binding, const ReadbackBuffer& buffer);

/// Makes shader writes to persistently mapped buffers visible to the CPU once a later fence
/// signals.
void barrierForMappedReads();

}  // namespace bodhi::gl
