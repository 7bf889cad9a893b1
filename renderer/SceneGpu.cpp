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
    for (const auto& m : s.meshes) mTriangles += m.indexCount / 3;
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

    mIndexedTriangles = s.indices.size() / 3;
    std::vector<std::uint32_t> triMaterial(mIndexedTriangles, 0);
    for (auto& mesh : mMeshes) {
        if (mesh.lods.empty()) mesh.lods.push_back({mesh.firstIndex, mesh.indexCount, 0.0f});
        for (const auto& lod : mesh.lods)
            for (std::uint32_t i = lod.firstIndex / 3;
                 i < (lod.firstIndex + lod.indexCount) / 3 && i < mIndexedTriangles; ++i)
                triMaterial[i] = static_cast<std::uint32_t>(std::max(mesh.material, 0));
        scene::Bounds b;
        for (std::uint32_t i = 0; i < mesh.indexCount; ++i)
            b.add(s.vertices[s.indices[mesh.firstIndex + i]].position);
        mMeshBounds.push_back(
            {b.valid() ? b.center() : glm::vec3(0), b.valid() ? b.radius() : 0.0f});
    }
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

std::vector<int> SceneGpu::lodLevels(const scene::LodView& view, float targetPixels) const {
    std::vector<int> levels(mMeshes.size(), 0);
    for (std::size_t i = 0; i < mMeshes.size(); ++i)
        levels[i] = scene::chooseLod(mMeshes[i], mMeshBounds[i].centre, mMeshBounds[i].radius, view,
                                     targetPixels);
    return levels;
}

std::vector<TriangleRange> SceneGpu::ranges(const std::vector<int>& levels) const {
    std::vector<TriangleRange> out;
    for (std::size_t i = 0; i < mMeshes.size(); ++i) {
        const auto& lod = mMeshes[i].lods[i < levels.size() ? std::size_t(levels[i]) : 0];
        out.push_back({lod.firstIndex / 3, lod.indexCount / 3});
    }
    return out;
}

void SceneGpu::draw(bool withMaterials, const std::vector<int>& levels) const {
    glBindVertexArray(mVao.get());
    for (std::size_t i = 0; i < mMeshes.size(); ++i) {
        const auto& mesh = mMeshes[i];
        if (withMaterials) bindMaterial(static_cast<std::size_t>(mesh.material));
        const auto& lod = mesh.lods[i < levels.size() ? std::size_t(levels[i]) : 0];
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(lod.indexCount), GL_UNSIGNED_INT,
                       reinterpret_cast<const void*>(std::uintptr_t(lod.firstIndex) * 4));
    }
    glBindVertexArray(0);
}

}  // namespace bodhi::render
