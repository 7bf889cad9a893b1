#pragma once
// OpenGL 4.5 core entry points (linked directly from glvnd's libOpenGL) and move-only RAII owners
// for GL names. No raw GLuint escapes renderer/gl except through get()/release().
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace bodhi::gl {

struct GlError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Tag for objects created later (magnum's NoCreate): holds no GL name yet.
struct NoCreateT {};
inline constexpr NoCreateT NoCreate{};

template <void (*Delete)(GLuint)>
class Object {
public:
    Object() = default;
    explicit Object(NoCreateT) {}
    static Object wrap(GLuint id) {
        Object o;
        o.mId = id;
        return o;
    }
    ~Object() { reset(); }
    Object(Object&& o) noexcept : mId(std::exchange(o.mId, 0)) {}
    Object& operator=(Object&& o) noexcept {
        if (this != &o) {
            reset();
            mId = std::exchange(o.mId, 0);
        }
        return *this;
    }
    Object(const Object&) = delete;
    Object& operator=(const Object&) = delete;

    GLuint get() const { return mId; }
    GLuint release() { return std::exchange(mId, 0); }
    explicit operator bool() const { return mId != 0; }
    void reset() {
        if (mId) Delete(mId);
        mId = 0;
    }

protected:
    GLuint mId = 0;
};

namespace detail {
inline void deleteBuffer(GLuint id) {
    glDeleteBuffers(1, &id);
}
inline void deleteTexture(GLuint id) {
    glDeleteTextures(1, &id);
}
inline void deleteFramebuffer(GLuint id) {
    glDeleteFramebuffers(1, &id);
}
inline void deleteVertexArray(GLuint id) {
    glDeleteVertexArrays(1, &id);
}
inline void deleteProgram(GLuint id) {
    glDeleteProgram(id);
}
inline void deleteQuery(GLuint id) {
    glDeleteQueries(1, &id);
}
inline void deleteSampler(GLuint id) {
    glDeleteSamplers(1, &id);
}
}  // namespace detail

class Buffer : public Object<detail::deleteBuffer> {
public:
    using Object::Object;
    /// Immutable storage of `bytes` (data may be null). flags: glNamedBufferStorage flags.
    static Buffer create(std::size_t bytes, const void* data = nullptr,
                         GLbitfield flags = GL_DYNAMIC_STORAGE_BIT);
    std::size_t size() const { return mSize; }
    void upload(const void* data, std::size_t bytes, std::size_t offset = 0);

private:
    std::size_t mSize = 0;
};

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
    Buffer mBuffer{NoCreate};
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

class Texture : public Object<detail::deleteTexture> {
public:
    using Object::Object;
    static Texture create2D(GLenum internalFormat, int width, int height, int levels = 1);
    static Texture createCube(GLenum internalFormat, int size, int levels = 1);
    int width() const { return mWidth; }
    int height() const { return mHeight; }
    GLenum format() const { return mFormat; }
    void setFilter(GLenum minFilter, GLenum magFilter);
    void setWrap(GLenum wrap);

private:
    int mWidth = 0, mHeight = 0;
    GLenum mFormat = 0;
};

class Framebuffer : public Object<detail::deleteFramebuffer> {
public:
    using Object::Object;
    static Framebuffer create();
    void attach(GLenum attachment, const Texture& tex, int level = 0);
    /// Sets draw buffers to GL_COLOR_ATTACHMENT0..n-1 and checks completeness (throws).
    void finish(int colorAttachments, std::string_view what);
};

/// Queues a copy of an RGBA8 texture (level 0) into `dst` at `offset` (tightly packed rows, as
/// stored): the transfer runs on the GPU's timeline, nothing waits for it here.
void readPixelsAsync(const Framebuffer& fbo, const Texture& tex, const ReadbackBuffer& dst,
                     std::size_t offset);

class VertexArray : public Object<detail::deleteVertexArray> {
public:
    using Object::Object;
    static VertexArray create();
};

class Sampler : public Object<detail::deleteSampler> {
public:
    using Object::Object;
    static Sampler create(GLenum minFilter, GLenum magFilter, GLenum wrap);
};

class Program : public Object<detail::deleteProgram> {
public:
    using Object::Object;
    /// Compiles embedded shader files (by file name) with the shared header prepended. Throws
    /// GlError naming the file and carrying the driver's info log.
    static Program compute(std::string_view file, std::string_view defines = {});
    static Program graphics(std::string_view vertexFile, std::string_view fragmentFile,
                            std::string_view defines = {});
    /// A compute program from GLSL text (tests): the shared header and common.glsl still precede
    /// it.
    static Program computeFromText(std::string_view name, std::string_view body);
    void use() const { glUseProgram(mId); }
    /// Sets a uint/int uniform by name (its location looked up once, then cached).
    void setUint(const std::string& name, GLuint value);
    void setInt(const std::string& name, GLint value);

private:
    GLint location(const std::string& name);
    std::map<std::string, GLint> mLocations;
};

// Compute work: the few calls the passes need, so that binds and dispatches read as what they do.
void bindStorage(int binding, const Buffer& buffer);
void bindUniformBlock(int binding, const Buffer& buffer);
void bindTexture(int unit, const Texture& texture);
/// Binds level 0 of `texture` as image `unit` (format: the texture's own).
void bindImage(int unit, const Texture& texture, GLenum access);
/// Runs `program` over groups (x, y, z), then makes its writes visible to every later read.
void dispatch(Program& program, int groupsX, int groupsY = 1, int groupsZ = 1);
/// As dispatch(), with the group counts read from `args` at `offset` (three uints).
void dispatchIndirect(Program& program, const Buffer& args, std::size_t offset = 0);
/// Whether the context offers an extension (e.g. "GL_NV_shader_atomic_int64").
bool hasExtension(std::string_view name);

/// Timestamp queries around passes; results gathered once per frame (the frame already syncs on
/// readback, so reading them costs no extra stall).
class GpuTimer {
public:
    GpuTimer() = default;
    GpuTimer(const GpuTimer&) = delete;
    GpuTimer& operator=(const GpuTimer&) = delete;
    ~GpuTimer();
    void begin(std::string name);
    void end();
    /// (name, ms) in the order begun. Blocks until the GPU has written the queries.
    std::vector<std::pair<std::string, double>> collect();

    struct Span {
        std::string name;
        GLuint start = 0, stop = 0;
    };
    /// Hands over the spans begun so far, so a frame still on the GPU keeps its own queries
    /// while the next frame begins new ones; collect(spans) once the frame's fence signalled.
    std::vector<Span> detach() { return std::exchange(mSpans, {}); }
    std::vector<std::pair<std::string, double>> collect(std::vector<Span>& spans);

private:
    std::vector<Span> mSpans;
    std::vector<GLuint> mFree;
    GLuint take();
};

/// Routes KHR_debug messages to the log (stderr), once per context.
void installDebugLog();
/// The embedded shader text of a file in renderer/ (generated at build time).
std::string_view shaderSource(std::string_view fileName);

}  // namespace bodhi::gl
