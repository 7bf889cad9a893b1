// Mesh primitives decoded as triangle lists (Primitives.h).
#include "renderer/scene/gltf/Primitives.h"

#include <algorithm>
#include <cmath>

#include "renderer/scene/gltf/Materials.h"
#include "renderer/scene/gltf/Refusal.h"

namespace bodhi::scene::gltf {
namespace {

// A primitive's attributes as read, `comps` floats per vertex (empty: absent).
struct Attributes {
    int posIndex = -1;
    std::vector<float> P, N, T, UV, C;
    int colorComps = 0;
};

Attributes readAttributes(const AccessorReader& rd, const tinygltf::Primitive& prim,
                          const std::string& el) {
    const std::string& path = rd.path;
    Attributes a;
    auto attr = [&](const char* name) {
        auto it = prim.attributes.find(name);
        return it == prim.attributes.end() ? -1 : it->second;
    };
    a.posIndex = attr("POSITION");
    if (a.posIndex < 0) fail(path, el + " has no POSITION attribute");
    a.P = rd.read<float>(a.posIndex, 3, false, el + " POSITION");
    const std::size_t n = a.P.size() / 3;
    auto sameCount = [&](const std::vector<float>& v, int comps, const char* name) {
        if (!v.empty() && v.size() != n * std::size_t(comps))
            fail(path, el + ": " + name + " has " + std::to_string(v.size() / comps) +
                           " elements, POSITION " + std::to_string(n));
    };
    if (int i = attr("NORMAL"); i >= 0) a.N = rd.read<float>(i, 3, false, el + " NORMAL");
    if (int i = attr("TANGENT"); i >= 0) a.T = rd.read<float>(i, 4, false, el + " TANGENT");
    if (int i = attr("TEXCOORD_0"); i >= 0) a.UV = rd.read<float>(i, 2, false, el + " TEXCOORD_0");
    if (int i = attr("COLOR_0"); i >= 0) {
        a.colorComps =
            tinygltf::GetNumComponentsInType(static_cast<uint32_t>(rd.accessor(i, el).type));
        if (a.colorComps != 3 && a.colorComps != 4)
            fail(path, el + ": COLOR_0 must be VEC3 or VEC4");
        a.C = rd.read<float>(i, a.colorComps, false, el + " COLOR_0");
    }
    sameCount(a.N, 3, "NORMAL");
    sameCount(a.T, 4, "TANGENT");
    sameCount(a.UV, 2, "TEXCOORD_0");
    sameCount(a.C, std::max(a.colorComps, 1), "COLOR_0");
    return a;
}

// The primitive's triangles as a list of indices below `n`.
std::vector<std::uint32_t> readIndices(const AccessorReader& rd, const tinygltf::Primitive& prim,
                                       const std::string& el, std::size_t n) {
    const std::string& path = rd.path;
    std::vector<std::uint32_t> raw;
    if (prim.indices >= 0) {
        raw = rd.read<std::uint32_t>(prim.indices, 1, true, el + " indices");
    } else {
        raw.resize(n);
        for (std::size_t i = 0; i < n; ++i) raw[i] = static_cast<std::uint32_t>(i);
    }
    const int mode = prim.mode == -1 ? 4 : prim.mode;
    if (mode == 4 && raw.size() % 3)
        fail(path, el + ": " + std::to_string(raw.size()) +
                       " indices are not a whole number of triangles");
    for (std::size_t i = 0; i < raw.size(); ++i)
        if (raw[i] >= n)
            fail(path, el + ": index " + std::to_string(raw[i]) + " (at " + std::to_string(i) +
                           ") is out of range (the primitive has " + std::to_string(n) +
                           " vertices)");
    return toList(mode, raw);
}

// Flat attribute arrays as vectors; positions must be finite, UVs that are not become 0.
void unpack(const Attributes& a, const std::string& el, const std::string& path, Decoded& d) {
    const std::size_t n = a.P.size() / 3;
    const auto& P = a.P;
    const auto& N = a.N;
    const auto& T = a.T;
    const auto& UV = a.UV;
    const auto& C = a.C;
    d.pos.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        d.pos[i] = glm::vec3(P[i * 3], P[i * 3 + 1], P[i * 3 + 2]);
        if (!finite(d.pos[i]))
            fail(path, "accessors[" + std::to_string(a.posIndex) + "] (" + el +
                           " POSITION): vertex " + std::to_string(i) +
                           " has a non-finite position");
    }
    if (!N.empty()) {
        d.nrm.resize(n);
        for (std::size_t i = 0; i < n; ++i)
            d.nrm[i] = glm::vec3(N[i * 3], N[i * 3 + 1], N[i * 3 + 2]);
    }
    if (!T.empty()) {
        d.tan.resize(n);
        for (std::size_t i = 0; i < n; ++i)
            d.tan[i] = glm::vec4(T[i * 4], T[i * 4 + 1], T[i * 4 + 2], T[i * 4 + 3]);
    }
    if (!UV.empty()) {
        d.uv.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            d.uv[i] = glm::vec2(UV[i * 2], UV[i * 2 + 1]);
            if (!std::isfinite(d.uv[i].x) || !std::isfinite(d.uv[i].y)) d.uv[i] = glm::vec2(0);
        }
    }
    if (!C.empty()) {
        d.col.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            glm::vec4 c(1.0f);
            for (int k = 0; k < a.colorComps; ++k) c[k] = clamp01(C[i * a.colorComps + k], 1.0);
            d.col[i] = c;
        }
    }
}

}  // namespace

bool isTriangles(int mode) {
    return mode == -1 || mode == TINYGLTF_MODE_TRIANGLES || mode == 5 || mode == 6;
}

std::uint64_t trianglesOf(int mode, std::uint64_t n) {
    if (mode == 5 || mode == 6) return n >= 3 ? n - 2 : 0;
    return n / 3;
}

std::vector<std::uint32_t> toList(int mode, const std::vector<std::uint32_t>& in) {
    if (mode != 5 && mode != 6) return in;
    std::vector<std::uint32_t> out;
    if (in.size() < 3) return out;
    out.reserve((in.size() - 2) * 3);
    for (std::size_t i = 0; i + 2 < in.size(); ++i) {
        if (mode == 5) {
            out.insert(out.end(), {in[i], in[i + 1 + i % 2], in[i + 2 - i % 2]});
        } else {
            out.insert(out.end(), {in[i + 1], in[i + 2], in[0]});
        }
    }
    return out;
}

Decoded decodePrimitive(const AccessorReader& rd, const tinygltf::Primitive& prim,
                        const std::string& el, int defaultMaterial) {
    Decoded d;
    const Attributes a = readAttributes(rd, prim, el);
    d.idx = readIndices(rd, prim, el, a.P.size() / 3);
    unpack(a, el, rd.path, d);
    if (prim.material >= defaultMaterial)
        fail(rd.path, el + ": material " + std::to_string(prim.material) + " does not exist");
    d.material = prim.material >= 0 ? prim.material : defaultMaterial;
    return d;
}

const std::vector<Decoded>& DecodedMeshes::operator()(int meshIndex) {
    auto& slot = mMeshes[meshIndex];
    if (slot) return *slot;
    slot.emplace();
    const auto& prims = mRd.m.meshes[meshIndex].primitives;
    for (std::size_t p = 0; p < prims.size(); ++p) {
        if (!isTriangles(prims[p].mode)) continue;
        const std::string el =
            "meshes[" + std::to_string(meshIndex) + "].primitives[" + std::to_string(p) + "]";
        slot->push_back(decodePrimitive(mRd, prims[p], el, mDefaultMaterial));
    }
    return *slot;
}

}  // namespace bodhi::scene::gltf
