#pragma once
// OpenGL 4.5 core entry points (linked directly from glvnd's libOpenGL) and move-only RAII owners
// for GL names. No raw GLuint escapes renderer/gl except through get().
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>

#include <cstdint>
#include <initializer_list>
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

template <void (*Delete)(GLuint)>
class Object {
public:
    /// Holds no GL name: the static create() functions make the objects.
    Object() = default;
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
inline void deleteSampler(GLuint id) {
    glDeleteSamplers(1, &id);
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

class Texture : public Object<detail::deleteTexture> {
public:
    using Object::Object;
    static Texture create2D(GLenum internalFormat, int width, int height, int levels = 1);
    static Texture createCube(GLenum internalFormat, int size, int levels = 1);
    /// `layers` 2D images of one size (a sampler2DArray; drawn into a layer at a time).
    static Texture create2DArray(GLenum internalFormat, int width, int height, int layers);
    int width() const { return mWidth; }
    int layers() const { return mLayers; }
    int height() const { return mHeight; }
    GLenum format() const { return mFormat; }
    void setFilter(GLenum minFilter, GLenum magFilter);
    void setWrap(GLenum wrap);
    /// Different wraps across (s) and down (t), e.g. a lat-long map: repeat, clamp.
    void setWrap(GLenum s, GLenum t);
    /// Replaces a whole level of a 2D texture from tightly packed `format`/`type` pixels.
    void upload(const void* pixels, GLenum format, GLenum type, int level = 0);
    /// Replaces level 0 of one face (0..5: +x -x +y -y +z -z) of a cube texture.
    void uploadFace(int face, const void* pixels, GLenum format, GLenum type);
    /// Fills the smaller levels from level 0.
    void generateMipmaps();
    void setMaxAnisotropy(float samples);
    /// Cube maps: filter across face edges.
    void setSeamless();
    /// Depth textures: sampled through a shadow sampler, each fetch compares its reference
    /// with the stored depth (lit where reference <= depth), the comparisons filtered.
    void setDepthCompare();

private:
    /// The object for a texture name just given storage (filters, clamp to edge).
    static Texture make(GLuint id, GLenum internalFormat, int width, int height, int layers,
                        int levels);
    int mWidth = 0, mHeight = 0, mLayers = 1;
    GLenum mFormat = 0;
};

/// Sampling state apart from a texture: bound to a unit (bindSampler), it replaces the
/// bound texture's own wrap, filter and anisotropy there.
class Sampler : public Object<detail::deleteSampler> {
public:
    using Object::Object;
    static Sampler create();
    void setFilter(GLenum minFilter, GLenum magFilter);
    void setWrap(GLenum s, GLenum t);
    void setMaxAnisotropy(float samples);
};

class Framebuffer : public Object<detail::deleteFramebuffer> {
public:
    using Object::Object;
    static Framebuffer create();
    void attach(GLenum attachment, const Texture& tex, int level = 0);
    /// Attaches one layer of an array texture (level 0).
    void attachLayer(GLenum attachment, const Texture& tex, int layer);
    /// Sets draw buffers to GL_COLOR_ATTACHMENT0..n-1 and checks completeness (throws).
    void finish(int colorAttachments, std::string_view what);
    /// Which of the first n colour attachments draws write (a disabled one drops its writes).
    void setDrawBuffers(std::initializer_list<bool> enabled);
    void clearColor(int attachment, const float rgba[4]);
    void clearDepth(float depth);
    void clearDepthStencil(float depth, int stencil);
};

/// Draws into `fbo` over w x h with the depth test (less) on, until endDraw().
void beginDraw(const Framebuffer& fbo, int width, int height);
void endDraw();

class VertexArray : public Object<detail::deleteVertexArray> {
public:
    using Object::Object;
    static VertexArray create();
    /// Vertex buffer binding point `binding` reads `buffer` with `stride` bytes a vertex.
    void setVertexBuffer(int binding, const Buffer& buffer, std::size_t stride);
    /// 32-bit indices.
    void setIndexBuffer(const Buffer& buffer);
    /// Attribute `location`: `components` of `type` at `offset` in binding's vertices
    /// (normalized: integer types read as 0..1).
    void setAttribute(int location, int binding, int components, GLenum type, bool normalized,
                      std::size_t offset);
};

/// Indexed triangle draws from a vertex array (its 32-bit index buffer).
class DrawTriangles {
public:
    explicit DrawTriangles(const VertexArray& vao);
    ~DrawTriangles();
    DrawTriangles(const DrawTriangles&) = delete;
    DrawTriangles& operator=(const DrawTriangles&) = delete;
    /// Back faces (counter-clockwise front) culled or drawn.
    void setCulling(bool cullBackFaces);
    void draw(std::uint32_t indexCount, std::uint32_t firstIndex);
};

class Program;
/// Runs `program`'s fragment shader over `fbo` (viewport w x h, no depth test) with one
/// full-screen triangle generated in the vertex shader (`vao` holds no attributes).
void drawFullScreenTriangle(Program& program, const Framebuffer& fbo, const VertexArray& vao,
                            int width, int height);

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
void bindSampler(int unit, const Sampler& sampler);
/// Binds level 0 of `texture` as image `unit` (format: the texture's own).
void bindImage(int unit, const Texture& texture, GLenum access);
/// Binds every layer (a cube's six faces) of `level` of `texture` as image `unit`.
void bindImageLayers(int unit, const Texture& texture, int level, GLenum access);
/// Runs `program` over groups (x, y, z), then makes its writes visible to every later read.
void dispatch(Program& program, int groupsX, int groupsY = 1, int groupsZ = 1);
/// As dispatch(), without the barrier: the next dispatch may overlap this one. The caller puts
/// computeBarrier() before whatever reads (or overwrites) what this one writes.
void dispatchUnordered(Program& program, int groupsX, int groupsY = 1, int groupsZ = 1);
/// Makes every shader write issued so far visible to every later read (dispatch()'s barrier).
void computeBarrier();
/// As dispatch(), with the group counts read from `args` at `offset` (three uints).
void dispatchIndirect(Program& program, const Buffer& args, std::size_t offset = 0);
/// Debug names (KHR_debug object labels): what a driver message, a GPU capture or a profiler
/// calls the object.
void label(const Texture& texture, std::string_view name);
void label(const Buffer& buffer, std::string_view name);
void label(const Framebuffer& framebuffer, std::string_view name);

/// Whether the context offers an extension (e.g. "GL_NV_shader_atomic_int64").
bool hasExtension(std::string_view name);

/// What the current context says it is.
struct ContextInfo {
    std::string renderer, vendor, version;
};
ContextInfo contextInfo();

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
    /// Brackets a frame's GPU work. Not detailed: the begin()/end() pairs inside are not
    /// recorded and one span named kFrameSpan covers the whole frame instead.
    void beginFrame(bool detailed);
    void endFrame();
    static constexpr const char* kFrameSpan = "(frame)";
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
    bool mCoarse = false;  ///< inside a frame that is not detailed
    std::vector<GLuint> mFree;
    GLuint take();
};

/// Routes KHR_debug messages to the log (stderr), once per context.
void installDebugLog();
/// The embedded shader text of a file in renderer/ (generated at build time).
std::string_view shaderSource(std::string_view fileName);
/// The whole source the driver is given for `file` built with `defines`: the version line, the
/// defines, the shared headers, then the file with its #includes expanded (no GL call).
std::string assembleShader(std::string_view file, std::string_view defines);

}  // namespace bodhi::gl
