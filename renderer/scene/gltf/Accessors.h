#pragma once
// Accessor decoding with checked arithmetic: every range an accessor (or its sparse part) reads is
// checked against its bufferView and buffer with overflow-checked sums before anything is
// allocated for it; component types are those glTF 2.0 allows where the data is used.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <tiny_gltf.h>

namespace bodhi::scene::gltf {

struct AccessorReader {
    const tinygltf::Model& m;
    const std::string& path;
    bool quantized;             // KHR_mesh_quantization: integer attributes may be unnormalised
    std::uint64_t maxElements;  // more elements in one accessor are refused

    /// Where the `count` elements of `elemSize` bytes, `stride` apart, start in bufferView
    /// `bvIndex` plus `offset`; refuses any range past the view or its buffer.
    const unsigned char* range(const std::string& el, int bvIndex, std::uint64_t offset,
                               std::uint64_t count, std::uint64_t elemSize,
                               std::uint64_t* strideOut, bool allowStride) const;

    /// One component of glTF component type `type` at `q`, normalised to [0, 1] / [-1, 1] if
    /// `normalized`; 0 for an unknown type.
    static double component(int type, bool normalized, const unsigned char* q);

    /// Accessor `index`, named in messages as used by `user`; refuses a missing one.
    const tinygltf::Accessor& accessor(int index, const std::string& user) const;

    /// Accessor `index` as `comps` values per element. `integers`: index data (unsigned integer
    /// types only, never normalised). Otherwise integer types are normalised as glTF says, unless
    /// KHR_mesh_quantization lets the accessor say otherwise. T is float or std::uint32_t.
    template <class T>
    std::vector<T> read(int index, int comps, bool integers, const std::string& user) const;

private:
    using Store = std::function<void(std::size_t element, const unsigned char* bytes)>;
    // Sparse substitution of accessor `acc` (named `el`) with elements of `elem` bytes: each
    // target index is checked (in range, increasing) before `store` writes it.
    void applySparse(const tinygltf::Accessor& acc, const std::string& el, std::uint64_t elem,
                     const Store& store) const;
};

/// Refuses accessor `index` if its count cannot fit in its bufferView: a malformed file, said
/// before the counts reach the limits (whose message would ask for a limit no value satisfies).
void checkCountFits(const tinygltf::Model& model, int index, const std::string& path);

}  // namespace bodhi::scene::gltf
