#include "renderer/SceneGpu.h"

#include <algorithm>
#include <cmath>

#include "renderer/gpu/Shared.h"

namespace bodhi::render {
namespace {

gl::Texture uploadImage(const scene::Image& img, float maxAnisotropy) {
    int levels = 1 + static_cast<int>(std::floor(std::log2(std::max(img.width, img.height))));
    auto t =
        gl::Texture::create2D(img.srgb ? GL_SRGB8_ALPHA8 : GL_RGBA8, img.width, img.height, levels);
    t.upload(img.rgba8.data(), GL_RGBA, GL_UNSIGNED_BYTE);
    t.generateMipmaps();
    t.setWrap(GL_REPEAT);
    t.setFilter(GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR);
    t.setMaxAnisotropy(maxAnisotropy);
    return t;
}

/// The GL sampler object of a glTF sampler; anisotropy only where the chain is filtered.
gl::Sampler makeSampler(const scene::Sampler& smp, float maxAnisotropy) {
    using W = scene::Sampler::Wrap;
    using F = scene::Sampler::Filter;
    auto wrap = [](W w) {
        return w == W::ClampToEdge      ? GL_CLAMP_TO_EDGE
               : w == W::MirroredRepeat ? GL_MIRRORED_REPEAT
                                        : GL_REPEAT;
    };
    GLenum min = smp.min == F::Nearest ? GL_NEAREST : GL_LINEAR;
    if (smp.mipmaps) {
        const bool nearestMip = smp.mip == F::Nearest;
        min = smp.min == F::Nearest
                  ? (nearestMip ? GL_NEAREST_MIPMAP_NEAREST : GL_NEAREST_MIPMAP_LINEAR)
                  : (nearestMip ? GL_LINEAR_MIPMAP_NEAREST : GL_LINEAR_MIPMAP_LINEAR);
    }
    auto s = gl::Sampler::create();
    s.setWrap(wrap(smp.wrapS), wrap(smp.wrapT));
    s.setFilter(min, smp.mag == F::Nearest ? GL_NEAREST : GL_LINEAR);
    const bool filtered = smp.mipmaps && smp.min == F::Linear && smp.mag == F::Linear;
    s.setMaxAnisotropy(filtered ? maxAnisotropy : 1.0f);
    return s;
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
    mVao.setVertexBuffer(0, mVbo, sizeof(scene::Vertex));
    mVao.setIndexBuffer(mIbo);
    auto attr = [&](int loc, int comps, std::size_t offset) {
        mVao.setAttribute(loc, 0, comps, GL_FLOAT, false, offset);
    };
    attr(gpu::kAttrPosition, 3, offsetof(scene::Vertex, position));
    attr(gpu::kAttrNormal, 3, offsetof(scene::Vertex, normal));
    attr(gpu::kAttrUv, 2, offsetof(scene::Vertex, uv));
    attr(gpu::kAttrTangent, 4, offsetof(scene::Vertex, tangent));

    // COLOR_0 as RGBA16 unorm (8 bytes a vertex, only for scenes that have it): linear colour
    // needs more than 8 bits in the darks. Without it the attribute stays disabled and the
    // material block tells the shaders not to read it.
    std::vector<std::uint16_t> colors;
    for (const auto& c : s.colors)
        for (int k = 0; k < 4; ++k)
            colors.push_back(
                static_cast<std::uint16_t>(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 65535.0f)));
    const bool hasColors = !colors.empty() && s.colors.size() == s.vertices.size();
    if (!hasColors) colors.assign(4, 65535);
    mColors = gl::Buffer::create(colors.size() * 2, colors.data(), 0);
    if (hasColors) {
        mVao.setVertexBuffer(1, mColors, 8);
        mVao.setAttribute(gpu::kAttrColor, 1, 4, GL_UNSIGNED_SHORT, true, 0);
    }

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
    // The 1x1 defaults sit behind the scene's own images, so a material names any texture by
    // index (stable when the scene moves).
    const std::size_t white = mTextures.size(), flatNormal = white + 1;
    mTextures.push_back(solid(255, 255, 255));
    mTextures.push_back(solid(128, 128, 255));
    auto view = [&](int image, std::size_t fallback) {
        return image >= 0 ? std::size_t(image) : fallback;
    };
    // One sampler object per distinct glTF sampler; the 1x1 defaults read with the first.
    auto samplerOf = [&](const scene::Sampler& smp) {
        auto it = std::find(mSamplerKeys.begin(), mSamplerKeys.end(), smp);
        if (it != mSamplerKeys.end()) return std::size_t(it - mSamplerKeys.begin());
        mSamplerKeys.push_back(smp);
        mSamplers.push_back(makeSampler(smp, maxAnisotropy));
        return mSamplers.size() - 1;
    };
    samplerOf(scene::Sampler{});
    auto uvRows = [](const scene::UvTransform& t, glm::vec4* rows) {
        const glm::mat3 a = t.matrix();  // column-major: a[col][row]
        rows[0] = {a[0][0], a[1][0], a[2][0], 0.0f};
        rows[1] = {a[0][1], a[1][1], a[2][1], 0.0f};
    };
    for (const auto& m : s.materials) {
        gpu::MaterialUniforms mu{};
        mu.baseColor = m.baseColor;
        mu.params = {m.roughness, m.albedoImage >= 0, m.normalImage >= 0, m.heightImage >= 0};
        mu.params2 = {m.uvScale, m.heightToRoughness, m.f0, m.normalScale};
        mu.metal = {m.metallic, m.metallicRoughnessImage >= 0, m.occlusionImage >= 0,
                    m.occlusionStrength};
        mu.emissive = {m.emissive, m.emissiveImage >= 0};
        const int mode = m.alphaMode == scene::AlphaMode::Mask    ? gpu::kAlphaMask
                         : m.alphaMode == scene::AlphaMode::Blend ? gpu::kAlphaBlend
                                                                  : gpu::kAlphaOpaque;
        mu.alpha = {float(mode), m.alphaCutoff, hasColors ? 1.0f : 0.0f,
                    m.perceptualRoughness ? 1.0f : 0.0f};
        uvRows(m.albedoUv, &mu.uvTransform[0]);
        uvRows(m.normalUv, &mu.uvTransform[2]);
        uvRows(m.metallicRoughnessUv, &mu.uvTransform[4]);
        uvRows(m.occlusionUv, &mu.uvTransform[6]);
        uvRows(m.emissiveUv, &mu.uvTransform[8]);
        if (m.emissive != glm::vec3(0.0f) || m.occlusionImage >= 0) mEmissiveOrOcclusion = true;
        MaterialGpu g;
        g.ubo = gl::Buffer::create(sizeof(mu), &mu, 0);
        g.albedo = view(m.albedoImage, white);
        g.normal = view(m.normalImage, flatNormal);
        g.height = view(m.heightImage, white);
        g.metalRough = view(m.metallicRoughnessImage, white);
        g.occlusion = view(m.occlusionImage, white);
        g.emissive = view(m.emissiveImage, white);
        g.albedoSampler = m.albedoImage >= 0 ? samplerOf(m.albedoSampler) : 0;
        g.normalSampler = m.normalImage >= 0 ? samplerOf(m.normalSampler) : 0;
        g.heightSampler = m.heightImage >= 0 ? samplerOf(m.heightSampler) : 0;
        g.metalRoughSampler =
            m.metallicRoughnessImage >= 0 ? samplerOf(m.metallicRoughnessSampler) : 0;
        g.occlusionSampler = m.occlusionImage >= 0 ? samplerOf(m.occlusionSampler) : 0;
        g.emissiveSampler = m.emissiveImage >= 0 ? samplerOf(m.emissiveSampler) : 0;
        g.singleSided = !m.doubleSided;
        g.alphaTested = mode != gpu::kAlphaOpaque;
        mAlphaTested = mAlphaTested || g.alphaTested;
        mMaterials.push_back(std::move(g));
    }
    mFocus = scene::focusBounds(s);
}

void SceneGpu::bindMaterial(std::size_t i) const {
    const auto& m = mMaterials[i];
    gl::bindUniformBlock(gpu::kUboMaterial, m.ubo);
    gl::bindTexture(gpu::kTexMatAlbedo, mTextures[m.albedo]);
    gl::bindTexture(gpu::kTexMatNormal, mTextures[m.normal]);
    gl::bindTexture(gpu::kTexMatHeight, mTextures[m.height]);
    gl::bindTexture(gpu::kTexMatMetalRough, mTextures[m.metalRough]);
    gl::bindTexture(gpu::kTexMatOcclusion, mTextures[m.occlusion]);
    gl::bindTexture(gpu::kTexMatEmissive, mTextures[m.emissive]);
    gl::bindSampler(gpu::kTexMatAlbedo, mSamplers[m.albedoSampler]);
    gl::bindSampler(gpu::kTexMatNormal, mSamplers[m.normalSampler]);
    gl::bindSampler(gpu::kTexMatHeight, mSamplers[m.heightSampler]);
    gl::bindSampler(gpu::kTexMatMetalRough, mSamplers[m.metalRoughSampler]);
    gl::bindSampler(gpu::kTexMatOcclusion, mSamplers[m.occlusionSampler]);
    gl::bindSampler(gpu::kTexMatEmissive, mSamplers[m.emissiveSampler]);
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
        const auto material = static_cast<std::size_t>(std::max(mMeshes[i].material, 0));
        const bool known = material < mMaterials.size();
        out.push_back({lod.firstIndex / 3, lod.indexCount / 3, material,
                       known && mMaterials[material].singleSided,
                       known && mMaterials[material].alphaTested});
    }
    return out;
}

void SceneGpu::draw(DrawPass pass, DrawSet set, const std::vector<int>& levels) const {
    gl::DrawTriangles draws(mVao);
    for (std::size_t i = 0; i < mMeshes.size(); ++i) {
        const auto& mesh = mMeshes[i];
        const auto material = static_cast<std::size_t>(mesh.material);
        if (mMaterials[material].alphaTested != (set == DrawSet::AlphaTested)) continue;
        bindMaterial(material);
        // Culling follows glTF's doubleSided; the shadow map keeps both faces of every mesh.
        draws.setCulling(pass == DrawPass::GBuffer && mMaterials[material].singleSided);
        const auto& lod = mesh.lods[i < levels.size() ? std::size_t(levels[i]) : 0];
        draws.draw(lod.indexCount, lod.firstIndex);
    }
}

}  // namespace bodhi::render
