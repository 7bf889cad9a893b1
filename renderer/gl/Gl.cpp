#include "renderer/gl/Gl.h"

#include <algorithm>
#include <cstdio>

namespace bodhi::gl {

Buffer Buffer::create(std::size_t bytes, const void* data, GLbitfield flags) {
    GLuint id = 0;
    glCreateBuffers(1, &id);
    glNamedBufferStorage(id, static_cast<GLsizeiptr>(bytes ? bytes : 4), data, flags);
    Buffer b;
    b.mId = id;
    b.mSize = bytes;
    return b;
}

void Buffer::upload(const void* data, std::size_t bytes, std::size_t offset) {
    if (offset + bytes > mSize) throw GlError("buffer upload past its end");
    glNamedBufferSubData(mId, static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes), data);
}

Texture Texture::make(GLuint id, GLenum internalFormat, int width, int height, int layers,
                      int levels) {
    Texture t;
    t.mId = id;
    t.mWidth = width;
    t.mHeight = height;
    t.mLayers = layers;
    t.mFormat = internalFormat;
    t.setFilter(levels > 1 ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR, GL_LINEAR);
    t.setWrap(GL_CLAMP_TO_EDGE);
    return t;
}

Texture Texture::create2D(GLenum internalFormat, int width, int height, int levels) {
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &id);
    glTextureStorage2D(id, levels, internalFormat, width, height);
    return make(id, internalFormat, width, height, 1, levels);
}

Texture Texture::createCube(GLenum internalFormat, int size, int levels) {
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_CUBE_MAP, 1, &id);
    glTextureStorage2D(id, levels, internalFormat, size, size);
    return make(id, internalFormat, size, size, 1, levels);
}

Texture Texture::create2DArray(GLenum internalFormat, int width, int height, int layers) {
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &id);
    glTextureStorage3D(id, 1, internalFormat, width, height, layers);
    return make(id, internalFormat, width, height, layers, 1);
}

void Texture::setFilter(GLenum minFilter, GLenum magFilter) {
    glTextureParameteri(mId, GL_TEXTURE_MIN_FILTER, static_cast<GLint>(minFilter));
    glTextureParameteri(mId, GL_TEXTURE_MAG_FILTER, static_cast<GLint>(magFilter));
}

void Texture::setWrap(GLenum wrap) {
    glTextureParameteri(mId, GL_TEXTURE_WRAP_S, static_cast<GLint>(wrap));
    glTextureParameteri(mId, GL_TEXTURE_WRAP_T, static_cast<GLint>(wrap));
    glTextureParameteri(mId, GL_TEXTURE_WRAP_R, static_cast<GLint>(wrap));
}

void Texture::setWrap(GLenum s, GLenum t) {
    glTextureParameteri(mId, GL_TEXTURE_WRAP_S, static_cast<GLint>(s));
    glTextureParameteri(mId, GL_TEXTURE_WRAP_T, static_cast<GLint>(t));
}

void Texture::upload(const void* pixels, GLenum format, GLenum type, int level) {
    const int w = std::max(1, mWidth >> level), h = std::max(1, mHeight >> level);
    glTextureSubImage2D(mId, level, 0, 0, w, h, format, type, pixels);
}

void Texture::uploadFace(int face, const void* pixels, GLenum format, GLenum type) {
    glTextureSubImage3D(mId, 0, 0, 0, face, mWidth, mHeight, 1, format, type, pixels);
}

void Texture::generateMipmaps() {
    glGenerateTextureMipmap(mId);
}

void Texture::setMaxAnisotropy(float samples) {
    glTextureParameterf(mId, GL_TEXTURE_MAX_ANISOTROPY, samples);
}

void Texture::setDepthCompare() {
    glTextureParameteri(mId, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTextureParameteri(mId, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
}

void Texture::setSeamless() {
    glTextureParameteri(mId, GL_TEXTURE_CUBE_MAP_SEAMLESS, GL_TRUE);
}

Framebuffer Framebuffer::create() {
    GLuint id = 0;
    glCreateFramebuffers(1, &id);
    Framebuffer f;
    f.mId = id;
    return f;
}

void Framebuffer::attach(GLenum attachment, const Texture& tex, int level) {
    glNamedFramebufferTexture(mId, attachment, tex.get(), level);
}

void Framebuffer::attachLayer(GLenum attachment, const Texture& tex, int layer) {
    glNamedFramebufferTextureLayer(mId, attachment, tex.get(), 0, layer);
}

void Framebuffer::finish(int colorAttachments, std::string_view what) {
    std::vector<GLenum> bufs;
    for (int i = 0; i < colorAttachments; ++i) bufs.push_back(GL_COLOR_ATTACHMENT0 + i);
    if (bufs.empty())
        glNamedFramebufferDrawBuffer(mId, GL_NONE);
    else
        glNamedFramebufferDrawBuffers(mId, static_cast<GLsizei>(bufs.size()), bufs.data());
    GLenum st = glCheckNamedFramebufferStatus(mId, GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE)
        throw GlError("framebuffer '" + std::string(what) + "' incomplete: 0x" +
                      std::to_string(st));
}

void Framebuffer::setDrawBuffers(std::initializer_list<bool> enabled) {
    GLenum bufs[8];
    GLsizei n = 0;
    for (bool on : enabled) {
        bufs[n] = on ? GLenum(GL_COLOR_ATTACHMENT0 + n) : GLenum(GL_NONE);
        if (++n == 8) break;
    }
    glNamedFramebufferDrawBuffers(mId, n, bufs);
}

void Framebuffer::clearColor(int attachment, const float rgba[4]) {
    glClearNamedFramebufferfv(mId, GL_COLOR, attachment, rgba);
}

void Framebuffer::clearDepth(float depth) {
    glClearNamedFramebufferfv(mId, GL_DEPTH, 0, &depth);
}

void Framebuffer::clearDepthStencil(float depth, int stencil) {
    glClearNamedFramebufferfi(mId, GL_DEPTH_STENCIL, 0, depth, stencil);
}

void beginDraw(const Framebuffer& fbo, int width, int height) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo.get());
    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
}

void endDraw() {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void VertexArray::setVertexBuffer(int binding, const Buffer& buffer, std::size_t stride) {
    glVertexArrayVertexBuffer(mId, static_cast<GLuint>(binding), buffer.get(), 0,
                              static_cast<GLsizei>(stride));
}

void VertexArray::setIndexBuffer(const Buffer& buffer) {
    glVertexArrayElementBuffer(mId, buffer.get());
}

void VertexArray::setAttribute(int location, int binding, int components, GLenum type,
                               bool normalized, std::size_t offset) {
    const auto loc = static_cast<GLuint>(location);
    glEnableVertexArrayAttrib(mId, loc);
    glVertexArrayAttribFormat(mId, loc, components, type, normalized ? GL_TRUE : GL_FALSE,
                              static_cast<GLuint>(offset));
    glVertexArrayAttribBinding(mId, loc, static_cast<GLuint>(binding));
}

DrawTriangles::DrawTriangles(const VertexArray& vao) {
    glBindVertexArray(vao.get());
}

DrawTriangles::~DrawTriangles() {
    glDisable(GL_CULL_FACE);
    glBindVertexArray(0);
}

void DrawTriangles::setCulling(bool cullBackFaces) {
    if (cullBackFaces)
        glEnable(GL_CULL_FACE);
    else
        glDisable(GL_CULL_FACE);
}

void DrawTriangles::draw(std::uint32_t indexCount, std::uint32_t firstIndex) {
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(indexCount), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(std::uintptr_t(firstIndex) * 4));
}

VertexArray VertexArray::create() {
    GLuint id = 0;
    glCreateVertexArrays(1, &id);
    VertexArray v;
    v.mId = id;
    return v;
}

namespace {

// The driver's info log of a shader or program (getiv/getLog: the matching pair of GL calls).
template <typename GetIv, typename GetLog>
std::string infoLog(GLuint id, GetIv getiv, GetLog getLog) {
    GLint len = 0;
    getiv(id, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(len > 1 ? len : 1), '\0');
    getLog(id, len, nullptr, log.data());
    return log;
}

// `#include "file"` lines of a shader are replaced by that embedded file (source string 4 onward
// in the driver's messages), so code shared by two shaders lives once.
std::string expandIncludes(std::string_view body, int depth) {
    if (depth > 4) throw GlError("shader #include nested too deeply");
    std::string out;
    int line = 0, fileNo = 4 + depth;
    std::size_t pos = 0;
    while (pos < body.size()) {
        std::size_t end = body.find('\n', pos);
        if (end == std::string_view::npos) end = body.size();
        std::string_view l = body.substr(pos, end - pos);
        ++line;
        constexpr std::string_view kInc = "#include \"";
        if (l.substr(0, kInc.size()) == kInc) {
            std::size_t close = l.find('"', kInc.size());
            std::string name(l.substr(kInc.size(), close - kInc.size()));
            std::string_view inc = shaderSource(name);
            if (inc.empty()) throw GlError("shader include '" + name + "' is not embedded");
            out += "#line 1 " + std::to_string(fileNo) + "\n";
            out += expandIncludes(inc, depth + 1);
            out += "\n#line " + std::to_string(line + 1) + " " +
                   std::to_string(depth == 0 ? 0 : fileNo - 1) + "\n";
        } else {
            out += l;
            out += '\n';
        }
        pos = end + 1;
    }
    return out;
}

std::string assemble(std::string_view file, std::string_view defines, std::string_view text) {
    std::string_view body = text.empty() ? shaderSource(file) : text;
    if (body.empty()) throw GlError("shader '" + std::string(file) + "' is not embedded");
    std::string src = "#version 450 core\n";
    src += defines;
    src += "\n#line 1 1\n";
    src += shaderSource("Shared.h");
    src += "\n#line 1 3\n";
    src += shaderSource("ShadingMath.h");
    src += "\n#line 1 2\n";
    src += shaderSource("common.glsl");
    src += "\n#line 1 0\n";
    src += expandIncludes(body, 0);
    return src;
}

GLuint compileStage(GLenum type, std::string_view file, std::string_view defines,
                    std::string_view text = {}) {
    std::string src = assemble(file, defines, text);
    GLuint sh = glCreateShader(type);
    const char* p = src.c_str();
    glShaderSource(sh, 1, &p, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        std::string log = infoLog(sh, glGetShaderiv, glGetShaderInfoLog);
        glDeleteShader(sh);
        throw GlError("compiling " + std::string(file) +
                      " failed (source 0=this file, 1=Shared.h, 2=common.glsl, 3=ShadingMath.h, "
                      "4+=#includes):\n" +
                      log);
    }
    return sh;
}

GLuint link(std::initializer_list<GLuint> shaders, std::string_view what) {
    GLuint prog = glCreateProgram();
    for (GLuint s : shaders) glAttachShader(prog, s);
    glLinkProgram(prog);
    for (GLuint s : shaders) glDeleteShader(s);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) {
        std::string log = infoLog(prog, glGetProgramiv, glGetProgramInfoLog);
        glDeleteProgram(prog);
        throw GlError("linking " + std::string(what) + " failed:\n" + log);
    }
    glObjectLabel(GL_PROGRAM, prog, static_cast<GLsizei>(std::min<std::size_t>(what.size(), 200)),
                  what.data());
    return prog;
}

}  // namespace

std::string assembleShader(std::string_view file, std::string_view defines) {
    return assemble(file, defines, {});
}

Program Program::compute(std::string_view file, std::string_view defines) {
    Program p;
    p.mId = link({compileStage(GL_COMPUTE_SHADER, file, defines)}, file);
    return p;
}

Program Program::computeFromText(std::string_view name, std::string_view body) {
    Program p;
    p.mId = link({compileStage(GL_COMPUTE_SHADER, name, "", body)}, name);
    return p;
}

Program Program::graphics(std::string_view vertexFile, std::string_view fragmentFile,
                          std::string_view defines) {
    GLuint vs = compileStage(GL_VERTEX_SHADER, vertexFile, defines);
    GLuint fs = 0;
    try {
        fs = compileStage(GL_FRAGMENT_SHADER, fragmentFile, defines);
    } catch (...) {
        glDeleteShader(vs);
        throw;
    }
    Program p;
    p.mId = link({vs, fs}, std::string(vertexFile) + "+" + std::string(fragmentFile));
    return p;
}

GLint Program::location(const std::string& name) {
    auto it = mLocations.find(name);
    if (it != mLocations.end()) return it->second;
    GLint loc = glGetUniformLocation(mId, name.c_str());
    mLocations.emplace(name, loc);
    return loc;
}

void Program::setUint(const std::string& name, GLuint value) {
    glProgramUniform1ui(mId, location(name), value);
}

void Program::setInt(const std::string& name, GLint value) {
    glProgramUniform1i(mId, location(name), value);
}

void bindStorage(int binding, const Buffer& buffer) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(binding), buffer.get());
}

void bindUniformBlock(int binding, const Buffer& buffer) {
    glBindBufferBase(GL_UNIFORM_BUFFER, static_cast<GLuint>(binding), buffer.get());
}

void bindTexture(int unit, const Texture& texture) {
    glBindTextureUnit(static_cast<GLuint>(unit), texture.get());
}

void bindSampler(int unit, const Sampler& sampler) {
    glBindSampler(static_cast<GLuint>(unit), sampler.get());
}

Sampler Sampler::create() {
    GLuint id = 0;
    glCreateSamplers(1, &id);
    Sampler smp;
    smp.mId = id;
    return smp;
}

void Sampler::setFilter(GLenum minFilter, GLenum magFilter) {
    glSamplerParameteri(mId, GL_TEXTURE_MIN_FILTER, static_cast<GLint>(minFilter));
    glSamplerParameteri(mId, GL_TEXTURE_MAG_FILTER, static_cast<GLint>(magFilter));
}

void Sampler::setWrap(GLenum s, GLenum t) {
    glSamplerParameteri(mId, GL_TEXTURE_WRAP_S, static_cast<GLint>(s));
    glSamplerParameteri(mId, GL_TEXTURE_WRAP_T, static_cast<GLint>(t));
}

void Sampler::setMaxAnisotropy(float samples) {
    glSamplerParameterf(mId, GL_TEXTURE_MAX_ANISOTROPY, samples);
}

void bindImage(int unit, const Texture& texture, GLenum access) {
    glBindImageTexture(static_cast<GLuint>(unit), texture.get(), 0, GL_FALSE, 0, access,
                       texture.format());
}

void bindImageLayers(int unit, const Texture& texture, int level, GLenum access) {
    glBindImageTexture(static_cast<GLuint>(unit), texture.get(), level, GL_TRUE, 0, access,
                       texture.format());
}

namespace {
// Compute results feed storage reads, texture fetches, images and indirect dispatches alike.
constexpr GLbitfield kComputeBarrier = GL_SHADER_STORAGE_BARRIER_BIT |
                                       GL_TEXTURE_FETCH_BARRIER_BIT |
                                       GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_COMMAND_BARRIER_BIT |
                                       GL_TEXTURE_UPDATE_BARRIER_BIT | GL_FRAMEBUFFER_BARRIER_BIT;
}  // namespace

void dispatchUnordered(Program& program, int groupsX, int groupsY, int groupsZ) {
    if (groupsX <= 0 || groupsY <= 0 || groupsZ <= 0) return;
    program.use();
    glDispatchCompute(static_cast<GLuint>(groupsX), static_cast<GLuint>(groupsY),
                      static_cast<GLuint>(groupsZ));
}

void computeBarrier() { glMemoryBarrier(kComputeBarrier); }

void dispatch(Program& program, int groupsX, int groupsY, int groupsZ) {
    if (groupsX <= 0 || groupsY <= 0 || groupsZ <= 0) return;
    dispatchUnordered(program, groupsX, groupsY, groupsZ);
    computeBarrier();
}

void dispatchIndirect(Program& program, const Buffer& args, std::size_t offset) {
    program.use();
    glBindBuffer(GL_DISPATCH_INDIRECT_BUFFER, args.get());
    glDispatchComputeIndirect(static_cast<GLintptr>(offset));
    glBindBuffer(GL_DISPATCH_INDIRECT_BUFFER, 0);
    glMemoryBarrier(kComputeBarrier);
}

void drawFullScreenTriangle(Program& program, const Framebuffer& fbo, const VertexArray& vao,
                            int width, int height) {
    program.use();
    glBindFramebuffer(GL_FRAMEBUFFER, fbo.get());
    glViewport(0, 0, width, height);
    glDisable(GL_DEPTH_TEST);
    glBindVertexArray(vao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

namespace {
void labelObject(GLenum identifier, GLuint id, std::string_view name) {
    if (!id) return;
    GLint maxLength = 0;
    glGetIntegerv(GL_MAX_LABEL_LENGTH, &maxLength);
    const auto n = std::min<std::size_t>(name.size(), std::size_t(std::max(maxLength - 1, 0)));
    glObjectLabel(identifier, id, static_cast<GLsizei>(n), name.data());
}
}  // namespace

void label(const Texture& texture, std::string_view name) {
    labelObject(GL_TEXTURE, texture.get(), name);
}
void label(const Buffer& buffer, std::string_view name) {
    labelObject(GL_BUFFER, buffer.get(), name);
}
void label(const Framebuffer& framebuffer, std::string_view name) {
    labelObject(GL_FRAMEBUFFER, framebuffer.get(), name);
}

ContextInfo contextInfo() {
    auto str = [](GLenum e) {
        const auto* s = reinterpret_cast<const char*>(glGetString(e));
        return std::string(s ? s : "");
    };
    return {str(GL_RENDERER), str(GL_VENDOR), str(GL_VERSION)};
}

bool hasExtension(std::string_view name) {
    GLint n = 0;
    glGetIntegerv(GL_NUM_EXTENSIONS, &n);
    for (GLint i = 0; i < n; ++i) {
        const char* e =
            reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, static_cast<GLuint>(i)));
        if (e && name == e) return true;
    }
    return false;
}

GpuTimer::~GpuTimer() {
    for (auto& s : mSpans) {
        mFree.push_back(s.start);
        mFree.push_back(s.stop);
    }
    if (!mFree.empty()) glDeleteQueries(static_cast<GLsizei>(mFree.size()), mFree.data());
}

GLuint GpuTimer::take() {
    if (mFree.empty()) {
        GLuint ids[16];
        glCreateQueries(GL_TIMESTAMP, 16, ids);
        mFree.insert(mFree.end(), ids, ids + 16);
    }
    GLuint id = mFree.back();
    mFree.pop_back();
    return id;
}

void GpuTimer::begin(std::string name) {
    if (mCoarse) return;
    Span s{std::move(name), take(), take()};
    glQueryCounter(s.start, GL_TIMESTAMP);
    mSpans.push_back(std::move(s));
}

void GpuTimer::end() {
    if (mCoarse) return;
    glQueryCounter(mSpans.back().stop, GL_TIMESTAMP);
}

void GpuTimer::beginFrame(bool detailed) {
    mCoarse = false;
    if (detailed) return;
    begin(kFrameSpan);
    mCoarse = true;
}

void GpuTimer::endFrame() {
    if (!mCoarse) return;
    mCoarse = false;
    end();
}

std::vector<std::pair<std::string, double>> GpuTimer::collect() {
    return collect(mSpans);
}

std::vector<std::pair<std::string, double>> GpuTimer::collect(std::vector<Span>& spans) {
    std::vector<std::pair<std::string, double>> out;
    for (auto& s : spans) {
        GLuint64 a = 0, b = 0;
        glGetQueryObjectui64v(s.start, GL_QUERY_RESULT, &a);
        glGetQueryObjectui64v(s.stop, GL_QUERY_RESULT, &b);
        out.emplace_back(s.name, b > a ? static_cast<double>(b - a) * 1e-6 : 0.0);
        mFree.push_back(s.start);
        mFree.push_back(s.stop);
    }
    spans.clear();
    return out;
}

namespace {
void APIENTRY debugCallback(GLenum, GLenum type, GLuint id, GLenum severity, GLsizei,
                            const GLchar* message, const void*) {
    if (severity == GL_DEBUG_SEVERITY_NOTIFICATION) return;
    std::fprintf(stderr, "[gl] %s (type 0x%x id %u): %s\n",
                 severity == GL_DEBUG_SEVERITY_HIGH ? "error" : "warning", type, id, message);
}
}  // namespace

void installDebugLog() {
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(debugCallback, nullptr);
}

}  // namespace bodhi::gl
