// Accessor decoding with checked arithmetic (Accessors.h).
#include "renderer/scene/gltf/Accessors.h"

#include <algorithm>
#include <cstring>

#include "renderer/scene/gltf/Refusal.h"

namespace bodhi::scene::gltf {

const unsigned char* AccessorReader::range(const std::string& el, int bvIndex, std::uint64_t offset,
                                           std::uint64_t count, std::uint64_t elemSize,
                                           std::uint64_t* strideOut, bool allowStride) const {
    if (bvIndex < 0 || bvIndex >= int(m.bufferViews.size()))
        fail(path, el + ": bufferView " + std::to_string(bvIndex) + " does not exist");
    const auto& bv = m.bufferViews[bvIndex];
    const std::string bvName = "bufferViews[" + std::to_string(bvIndex) + "]";
    if (bv.buffer < 0 || bv.buffer >= int(m.buffers.size()))
        fail(path, bvName + ": buffer " + std::to_string(bv.buffer) + " does not exist");
    const auto& buf = m.buffers[bv.buffer].data;
    std::uint64_t viewEnd = 0;
    if (__builtin_add_overflow(std::uint64_t(bv.byteOffset), std::uint64_t(bv.byteLength),
                               &viewEnd) ||
        viewEnd > buf.size())
        fail(path, bvName + " (offset " + std::to_string(bv.byteOffset) + ", length " +
                       std::to_string(bv.byteLength) + ") lies past the end of buffers[" +
                       std::to_string(bv.buffer) + "] (" + std::to_string(buf.size()) + " bytes)");
    std::uint64_t stride = allowStride && bv.byteStride ? bv.byteStride : elemSize;
    if (allowStride && bv.byteStride && bv.byteStride < elemSize)
        fail(path, el + ": byteStride " + std::to_string(bv.byteStride) + " of " + bvName +
                       " is smaller than an element (" + std::to_string(elemSize) + " bytes)");
    *strideOut = stride;
    if (count == 0) return buf.data() + bv.byteOffset;
    std::uint64_t span = 0, end = 0;
    if (__builtin_mul_overflow(stride, count - 1, &span) ||
        __builtin_add_overflow(span, elemSize, &span) ||
        __builtin_add_overflow(span, offset, &end) || end > bv.byteLength)
        fail(path, el + ": " + std::to_string(count) + " elements of " + std::to_string(elemSize) +
                       " bytes, stride " + std::to_string(stride) + ", from offset " +
                       std::to_string(offset) + " read past the end of " + bvName + " (" +
                       std::to_string(bv.byteLength) + " bytes)");
    return buf.data() + bv.byteOffset + offset;
}

double AccessorReader::component(int type, bool normalized, const unsigned char* q) {
    switch (type) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float v;
            std::memcpy(&v, q, 4);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return normalized ? *q / 255.0 : *q;
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            auto s = static_cast<signed char>(*q);
            return normalized ? std::max(s / 127.0, -1.0) : s;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t s;
            std::memcpy(&s, q, 2);
            return normalized ? s / 65535.0 : s;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            std::int16_t s;
            std::memcpy(&s, q, 2);
            return normalized ? std::max(s / 32767.0, -1.0) : s;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            std::uint32_t s;
            std::memcpy(&s, q, 4);
            return s;
        }
        default:
            return 0;
    }
}

const tinygltf::Accessor& AccessorReader::accessor(int index, const std::string& user) const {
    if (index < 0 || index >= int(m.accessors.size()))
        fail(path, user + ": accessor " + std::to_string(index) + " does not exist");
    return m.accessors[index];
}

void AccessorReader::applySparse(const tinygltf::Accessor& acc, const std::string& el,
                                 std::uint64_t elem, const Store& store) const {
    const auto& sp = acc.sparse;
    const std::string sel = el + ".sparse";
    if (sp.count <= 0 || std::uint64_t(sp.count) > acc.count)
        fail(path, sel + ": count " + std::to_string(sp.count) + " is not in 1.." +
                       std::to_string(acc.count));
    const int itype = sp.indices.componentType;
    const int isize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(itype));
    if (itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(path, sel + ".indices: component type " + std::to_string(itype) +
                       " is not an unsigned integer");
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0)
        fail(path, sel + ": negative byteOffset");
    std::uint64_t s1 = 0, s2 = 0;
    const unsigned char* ib =
        range(sel + ".indices", sp.indices.bufferView, std::uint64_t(sp.indices.byteOffset),
              std::uint64_t(sp.count), std::uint64_t(isize), &s1, false);
    const unsigned char* vb =
        range(sel + ".values", sp.values.bufferView, std::uint64_t(sp.values.byteOffset),
              std::uint64_t(sp.count), elem, &s2, false);
    double last = -1;
    for (int i = 0; i < sp.count; ++i) {
        double target = component(itype, false, ib + std::size_t(i) * isize);
        if (target >= double(acc.count) || target <= last)
            fail(path, sel + ".indices[" + std::to_string(i) +
                           "] = " + std::to_string(std::uint64_t(target)) +
                           " is out of range or not increasing (" + std::to_string(acc.count) +
                           " elements)");
        last = target;
        store(std::size_t(target), vb + std::size_t(i) * elem);
    }
}

template <class T>
std::vector<T> AccessorReader::read(int index, int comps, bool integers,
                                    const std::string& user) const {
    const auto& acc = accessor(index, user);
    const std::string el = "accessors[" + std::to_string(index) + "]";
    const int n = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
    if (n != comps)
        fail(path, el + " (" + user + ") has " + std::to_string(n) +
                       " components per element, expected " + std::to_string(comps));
    const int ctype = acc.componentType;
    const int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(ctype));
    if (integers ? (ctype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                    ctype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                    ctype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                 : (csize <= 0 || ctype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ||
                    ctype == TINYGLTF_COMPONENT_TYPE_DOUBLE))
        fail(path, el + " (" + user + ") has component type " + std::to_string(ctype) +
                       ", which glTF 2.0 does not allow there");
    const bool normalized =
        !integers && ctype != TINYGLTF_COMPONENT_TYPE_FLOAT && (acc.normalized || !quantized);
    const std::uint64_t elem = std::uint64_t(csize) * comps;
    // The range is checked before anything is allocated for it.
    std::uint64_t stride = 0;
    const unsigned char* base = acc.bufferView >= 0 ? range(el, acc.bufferView, acc.byteOffset,
                                                            acc.count, elem, &stride, true)
                                                    : nullptr;
    if (acc.count > maxElements)
        fail(path, el + " has " + std::to_string(acc.count) +
                       " elements, more than the triangle limit can use (" +
                       std::to_string(maxElements) + ")");
    std::vector<T> out(acc.count * comps, T(0));  // no bufferView: zeros (then sparse)
    auto store = [&](std::size_t i, const unsigned char* p) {
        for (int c = 0; c < comps; ++c) {
            double v = component(ctype, normalized, p + std::size_t(c) * csize);
            out[i * comps + c] = static_cast<T>(v);
        }
    };
    if (base) {
        for (std::size_t i = 0; i < acc.count; ++i) store(i, base + stride * i);
    }
    if (acc.sparse.isSparse) applySparse(acc, el, elem, store);
    return out;
}

void checkCountFits(const tinygltf::Model& model, int index, const std::string& path) {
    const auto& acc = model.accessors[index];
    if (acc.bufferView < 0 || acc.bufferView >= int(model.bufferViews.size())) return;
    const int comps = tinygltf::GetNumComponentsInType(acc.type);
    const int componentBytes = tinygltf::GetComponentSizeInBytes(acc.componentType);
    if (comps <= 0 || componentBytes <= 0) return;  // refused with its reason when decoded
    const auto& bv = model.bufferViews[acc.bufferView];
    const std::uint64_t elem = std::uint64_t(comps) * std::uint64_t(componentBytes);
    const std::uint64_t stride = bv.byteStride ? bv.byteStride : elem;
    const std::uint64_t offset = acc.byteOffset;
    const std::uint64_t fits = bv.byteLength >= offset + elem && offset + elem >= offset
                                   ? (bv.byteLength - offset - elem) / stride + 1
                                   : 0;
    if (acc.count > fits)
        fail(path, "accessors[" + std::to_string(index) + "]: " + std::to_string(acc.count) +
                       " elements of " + std::to_string(elem) + " bytes, stride " +
                       std::to_string(stride) + ", from offset " + std::to_string(offset) +
                       " read past the end of bufferViews[" + std::to_string(acc.bufferView) +
                       "] (" + std::to_string(bv.byteLength) + " bytes)");
}

template std::vector<float> AccessorReader::read<float>(int, int, bool, const std::string&) const;
template std::vector<std::uint32_t> AccessorReader::read<std::uint32_t>(int, int, bool,
                                                                        const std::string&) const;

}  // namespace bodhi::scene::gltf
