#include "renderer/SceneGpu.h"

#include <algorithm>
#include <cmath>

#include "renderer/shaders/Shared.h"

namespace bodhi::render {
namespace {

gl::Texture uploadImage(const scene::Image& img, float maxAnisotropy) {
    int levels = 1 + static_cast<int>(std::floor(std::log2(std::max(img.width, img.height))));
    auto t =
        gl::Texture::create2D(img.srgb ? GL_SRGB8_ALPHA8 : GL_RGBA8, img.width, img.height, levels);
    glTextureSubImage2D(t.get(), 0, 0, 0, img.width, img.height, GL_RGBA, GL_UNSIGNED_BYTE,
                        img.rgba8.data());
    glGenerateTextureMipmap(t.get());
    t.setWrap(GL_REPEAT);
    t.setFilter(GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR);
    glTextureParameterf(t.get(), GL_TEXTURE_MAX_ANISOTROPY, maxAnisotropy);
    return t;
}

gl::Texture solid(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    scene::Image img{1, 1, {r, g, b, 255}, false};
    return uploadImage(img, 1.0f);
}

}  // namespace

SceneGpu::SceneGpu(const scene::Scene& s, float maxAnisotropy)
    : mMeshes(s.meshes), mBounds(s.bounds) {
    static std::uint64_t counter = 0;
    mGeneration = ++counter;
    mTriangles = s.triangleCount();
    mVbo = gl::Buffer::create(s.vertices.size() * sizeof(scene::Vertex), s.vertices.data(), 0);
    mIbo = gl::Buffer::create(s.indices.size() * sizeof(std::uint32_t), s.indices.data(), 0);
    mVao = gl::VertexArray::create();
    GLuint vao = mVao.get();
    glVertexArrayVertexBuffer(vao, 0, mVbo.get(), 0, sizeof(scene::Vertex));
    glVertexArrayElementBuffer(vao, mIbo.get());
    auto attr = [&](int loc, int comps, std::size_t offset) {
        glEnableVertexArrayAttrib(vao, static_cast<GLuint>(loc));
        glVertexArrayAttribFormat(vao, static_cast<GLuint>(loc), comps, GL_FLOAT, GL_FALSE,
                                  static_cast<GLuint>(offset));
        glVertexArrayAttribBinding(vao, static_cast<GLuint>(loc), 0);
    };
    attr(gpu::kAttrPosition, 3, offsetof(scene::Vertex, position));
    attr(gpu::kAttrNormal, 3, offsetof(scene::Vertex, normal));
    attr(gpu::kAttrUv, 2, offsetof(scene::Vertex, uv));
    attr(gpu::kAttrTangent, 4, offsetof(scene::Vertex, tangent));

    std::vector<std::uint32_t> triMaterial(mTriangles, 0);
    for (const auto& mesh : s.meshes)
        for (std::uint32_t i = mesh.firstIndex / 3;
             i < (mesh.firstIndex + mesh.indexCount) / 3 && i < mTriangles; ++i)
            triMaterial[i] = static_cast<std::uint32_t>(std::max(mesh.material, 0));
    mTriMaterial = gl::Buffer::create(triMaterial.size() * 4, triMaterial.data(), 0);

    for (const auto& img : s.images) mTextures.push_back(uploadImage(img, maxAnisotropy));
    mWhite = solid(255, 255, 255);
    mFlatNormal = solid(128, 128, 255);
    for (const auto& m : s.materials) {
        gpu::MaterialUniforms mu{};
        // Until the G-buffer reads metallic itself: a metal's base colour is its F0 and it has no
        // diffuse, so fold metallicFactor into the albedo and the scalar F0 the shader has.
        const glm::vec3 base(m.baseColor);
        const float baseF0 = std::max({base.r, base.g, base.b});
        mu.baseColor = glm::vec4(base * (1.0f - m.metallic), m.baseColor.a);
        const float f0 = m.f0 + (baseF0 - m.f0) * m.metallic;
        mu.params = {m.roughness, m.albedoImage >= 0, m.normalImage >= 0, m.heightImage >= 0};
        mu.params2 = {m.uvScale, m.heightToRoughness, f0, 0.0f};
        MaterialGpu g;
        g.ubo = gl::Buffer::create(sizeof(mu), &mu, 0);
        g.albedo = m.albedoImage >= 0 ? mTextures[m.albedoImage].get() : mWhite.get();
        g.normal = m.normalImage >= 0 ? mTextures[m.normalImage].get() : mFlatNormal.get();
        g.height = m.heightImage >= 0 ? mTextures[m.heightImage].get() : mWhite.get();
        mMaterials.push_back(std::move(g));
    }
    mFocus = scene::focusBounds(s);
}

void SceneGpu::bindMaterial(std::size_t i) const {
    const auto& m = mMaterials[i];
    glBindBufferBase(GL_UNIFORM_BUFFER, gpu::kUboMaterial, m.ubo.get());
    glBindTextureUnit(gpu::kTexMatAlbedo, m.albedo);
    glBindTextureUnit(gpu::kTexMatNormal, m.normal);
    glBindTextureUnit(gpu::kTexMatHeight, m.height);
}

void SceneGpu::draw(bool withMaterials) const {
    glBindVertexArray(mVao.get());
    for (const auto& mesh : mMeshes) {
        if (withMaterials) bindMaterial(static_cast<std::size_t>(mesh.material));
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh.indexCount), GL_UNSIGNED_INT,
                       reinterpret_cast<const void*>(std::uintptr_t(mesh.firstIndex) * 4));
    }
    glBindVertexArray(0);
}

}  // namespace bodhi::render
