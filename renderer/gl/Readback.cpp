#include "renderer/gl/Readback.h"

#include <string>

namespace bodhi::gl {

ReadbackBuffer ReadbackBuffer::create(std::size_t bytes) {
    constexpr GLbitfield kMap = GL_MAP_READ_BIT | GL_MAP_PERSISTENT_BIT | GL_MAP_COHERENT_BIT;
    ReadbackBuffer r;
    r.mBuffer = Buffer::create(bytes, nullptr, kMap | GL_CLIENT_STORAGE_BIT);
    r.mData = static_cast<const std::uint8_t*>(glMapNamedBufferRange(
        r.mBuffer.get(), 0, static_cast<GLsizeiptr>(bytes ? bytes : 4), kMap));
    if (!r.mData)
        throw GlError("mapping a " + std::to_string(bytes) + "-byte readback buffer failed");
    return r;
}

Fence Fence::insert() {
    Fence f;
    f.mSync = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
    glFlush();  // the fence must reach the GPU, or a later wait could wait forever
    return f;
}

bool Fence::wait(std::uint64_t timeoutNs) const {
    if (!mSync) return true;
    const GLenum r = glClientWaitSync(mSync, 0, timeoutNs);
    // GL_WAIT_FAILED (a lost context) counts as passed: no caller may wait on it forever.
    return r == GL_ALREADY_SIGNALED || r == GL_CONDITION_SATISFIED || r == GL_WAIT_FAILED;
}

void Fence::reset() {
    if (mSync) glDeleteSync(mSync);
    mSync = nullptr;
}

void readPixelsAsync(const Framebuffer& fbo, const Texture& tex, const ReadbackBuffer& dst,
                     std::size_t offset) {
    const std::size_t bytes = std::size_t(tex.width()) * tex.height() * 4;
    if (offset + bytes > dst.size()) throw GlError("readback past the end of its buffer");
    glNamedFramebufferTexture(fbo.get(), GL_COLOR_ATTACHMENT0, tex.get(), 0);
    glNamedFramebufferReadBuffer(fbo.get(), GL_COLOR_ATTACHMENT0);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo.get());
    glBindBuffer(GL_PIXEL_PACK_BUFFER, dst.get());
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    // With a pack buffer bound the pointer is an offset into it: the copy is queued, not waited.
    glReadPixels(0, 0, tex.width(), tex.height(), GL_RGBA, GL_UNSIGNED_BYTE,
                 reinterpret_cast<void*>(offset));
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
}

void readTexture(const Texture& tex, GLenum format, GLenum type, void* dst, std::size_t bytes) {
    glGetTextureImage(tex.get(), 0, format, type, static_cast<GLsizei>(bytes), dst);
}

void bindStorage(int binding, const ReadbackBuffer& buffer) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(binding), buffer.get());
}

void barrierForMappedReads() {
    glMemoryBarrier(GL_CLIENT_MAPPED_BUFFER_BARRIER_BIT);
}

}  // namespace bodhi::gl
