#include "protocol/Stream.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include "protocol/Json.h"

namespace bodhi::protocol {
using namespace core;
namespace {

// Explicit byte-by-byte little-endian writes: the layout is the documented one whatever the host.
class Writer {
public:
    explicit Writer(std::array<std::uint8_t, kFrameHeaderSize>& out) : mOut(out) {}
    template <class T>
    void put(std::size_t offset, T value) {
        using U = std::conditional_t<sizeof(T) == 8, std::uint64_t,
                                     std::conditional_t<sizeof(T) == 4, std::uint32_t,
                                                        std::conditional_t<sizeof(T) == 2,
                                                                           std::uint16_t,
                                                                           std::uint8_t>>>;
        const U u = std::bit_cast<U>(value);
        for (std::size_t i = 0; i < sizeof(T); ++i)
            mOut[offset + i] = static_cast<std::uint8_t>(u >> (8 * i));
    }

private:
    std::array<std::uint8_t, kFrameHeaderSize>& mOut;
};

template <class T>
T get(std::span<const std::uint8_t> in, std::size_t offset) {
    using U = std::conditional_t<
        sizeof(T) == 8, std::uint64_t,
        std::conditional_t<sizeof(T) == 4, std::uint32_t,
                           std::conditional_t<sizeof(T) == 2, std::uint16_t, std::uint8_t>>>;
    U u = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) u |= static_cast<U>(U(in[offset + i]) << (8 * i));
    return std::bit_cast<T>(u);
}

[[noreturn]] void fail(std::string path, const std::string& msg) {
    throw ValidationError(std::move(path), msg);
}

struct TypeInfo {
    std::string_view name;
    ClientMessageType type;
    std::vector<std::string_view> keys;  ///< patch keys the type may carry
};

const TypeInfo kTypes[] = {
    {"camera", ClientMessageType::Camera, {"camera"}},
    {"light", ClientMessageType::Light, {"light", "point_lights", "exposure", "sky"}},
    {"quality", ClientMessageType::Quality, {"quality", "jpeg_quality", "jpeg_chroma"}},
    {"stages", ClientMessageType::Stages, {"stages", "stage"}},
    {"resize", ClientMessageType::Resize, {"width", "height"}},
    {"patch", ClientMessageType::Patch,
     {"width", "height", "stage", "stages", "scene", "camera", "light", "point_lights",
      "exposure", "sky", "quality", "format", "jpeg_quality", "jpeg_chroma"}},
    {"stream", ClientMessageType::Stream, {}},
    {"stats", ClientMessageType::Stats, {}},
    {"keyframe", ClientMessageType::Keyframe, {}},
    {"cut", ClientMessageType::Cut, {"camera"}},
};
static_assert(std::size(kTypes) == kClientMessageTypes);

}  // namespace

std::array<std::uint8_t, kFrameHeaderSize> encodeFrameHeader(const FrameHeader& h) {
    std::array<std::uint8_t, kFrameHeaderSize> out{};
    Writer w(out);
    for (std::size_t i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(kFrameMagic[i]);
    w.put<std::uint16_t>(4, h.version);
    w.put<std::uint16_t>(6, static_cast<std::uint16_t>(kFrameHeaderSize));
    w.put<std::uint64_t>(8, h.frameId);
    w.put<std::uint64_t>(16, h.inputSeq);
    w.put<std::uint8_t>(24, static_cast<std::uint8_t>(h.stage));
    w.put<std::uint8_t>(25, static_cast<std::uint8_t>(h.format));
    w.put<std::uint16_t>(26, h.stageCount);
    w.put<std::uint32_t>(28, h.width);
    w.put<std::uint32_t>(32, h.height);
    w.put<float>(36, h.gpuMs);
    w.put<float>(40, h.readbackMs);
    w.put<float>(44, h.encodeMs);
    w.put<float>(48, h.renderCpuMs);
    w.put<std::uint32_t>(52, h.payloadSize);
    w.put<std::uint64_t>(56, h.serverTimeUs);
    w.put<std::uint32_t>(64, h.flags);
    w.put<std::uint32_t>(68, h.bitrateKbps);
    for (std::size_t i = 0; i < kHeaderPathMarks; ++i)
        w.put<std::uint32_t>(kPathOffset + 4 * i, h.pathUs[i]);
    w.put<std::uint32_t>(kPrevWriteOffset, h.prevWriteUs);
    return out;
}

std::vector<std::uint8_t> frameMessage(FrameHeader h, std::span<const std::uint8_t> payload) {
    h.payloadSize = static_cast<std::uint32_t>(payload.size());
    const auto header = encodeFrameHeader(h);
    // Sized up front and filled with memcpy (GCC 12 misreports reserve+insert).
    std::vector<std::uint8_t> msg(header.size() + payload.size());
    std::memcpy(msg.data(), header.data(), header.size());
    if (!payload.empty()) std::memcpy(msg.data() + header.size(), payload.data(), payload.size());
    return msg;
}

std::optional<FrameHeader> decodeFrameHeader(std::span<const std::uint8_t> in) {
    if (in.size() < kFrameHeaderSizeV1) return std::nullopt;  // headers of older versions too
    if (std::memcmp(in.data(), kFrameMagic.data(), 4) != 0) return std::nullopt;
    FrameHeader h;
    h.version = get<std::uint16_t>(in, 4);
    const auto headerSize = get<std::uint16_t>(in, 6);
    // A newer version may grow the header; it keeps these fields where they are.
    if (headerSize < kFrameHeaderSizeV1 || headerSize > in.size()) return std::nullopt;
    h.frameId = get<std::uint64_t>(in, 8);
    h.inputSeq = get<std::uint64_t>(in, 16);
    const auto stage = get<std::uint8_t>(in, 24);
    const auto format = get<std::uint8_t>(in, 25);
    if (stage >= kStageCount || format >= kImageFormatNames.size()) return std::nullopt;
    h.stage = static_cast<Stage>(stage);
    h.format = static_cast<ImageFormat>(format);
    h.stageCount = get<std::uint16_t>(in, 26);
    h.width = get<std::uint32_t>(in, 28);
    h.height = get<std::uint32_t>(in, 32);
    h.gpuMs = get<float>(in, 36);
    h.readbackMs = get<float>(in, 40);
    h.encodeMs = get<float>(in, 44);
    h.renderCpuMs = get<float>(in, 48);
    h.payloadSize = get<std::uint32_t>(in, 52);
    h.serverTimeUs = get<std::uint64_t>(in, 56);
    if (headerSize >= kFrameHeaderSizeV2) {
        h.flags = get<std::uint32_t>(in, 64);
        h.bitrateKbps = get<std::uint32_t>(in, 68);
    }
    if (headerSize >= kFrameHeaderSize) {
        for (std::size_t i = 0; i < kHeaderPathMarks; ++i)
            h.pathUs[i] = get<std::uint32_t>(in, kPathOffset + 4 * i);
        h.prevWriteUs = get<std::uint32_t>(in, kPrevWriteOffset);
    } else if (headerSize >= kFrameHeaderSizeV3) {
        // Six marks from Applied, timed from the read.
        for (std::size_t i = 1; i < kHeaderPathMarks; ++i)
            h.pathUs[i] = get<std::uint32_t>(in, kPathOffset + 4 * (i - 1));
        if (h.pathUs[1] != kNoPath) h.pathUs[0] = 0;
        h.prevWriteUs = get<std::uint32_t>(in, kPathOffset + 4 * (kHeaderPathMarks - 1));
    }
    if (h.payloadSize != in.size() - headerSize) return std::nullopt;
    return h;
}

bool isStreamSettingKey(std::string_view key) {
    return key == "fps" || key == "refine_ms" || key == "bitrate_kbps" || key == "adapt";
}

double defaultBitrateKbps(int width, int height) {
    const double pixels = double(width) * double(height) / (1920.0 * 1080.0);
    return std::max(kMinBitrateKbps, kDefaultBitrateKbps1080p * std::pow(pixels, 0.6));
}

StreamSettingsPatch parseStreamSettings(const nlohmann::json& j) {
    const auto number = [&](const char* key, double hi) -> std::optional<double> {
        auto it = j.find(key);
        if (it == j.end()) return std::nullopt;
        if (!it->is_number()) fail(key, "must be a number");
        const double v = it->get<double>();
        if (!std::isfinite(v) || v < 0.0 || v > hi)
            fail(key, "must be in [0, " + std::to_string(static_cast<int>(hi)) + "]");
        return v;
    };
    StreamSettingsPatch p{number("fps", kMaxStreamFps), number("refine_ms", kMaxRefineMs),
                          number("bitrate_kbps", kMaxBitrateKbps), std::nullopt};
    if (p.bitrateKbps && *p.bitrateKbps != 0.0 && *p.bitrateKbps < kMinBitrateKbps)
        fail("bitrate_kbps", "must be 0 (the default for the size) or in [" +
                                 std::to_string(static_cast<int>(kMinBitrateKbps)) + ", " +
                                 std::to_string(static_cast<int>(kMaxBitrateKbps)) + "]");
    if (auto it = j.find("adapt"); it != j.end()) {
        if (!it->is_boolean()) fail("adapt", "must be true or false");
        p.adapt = it->get<bool>();
    }
    return p;
}

void refine(FrameDesc& desc) {
    // A temporal frame at rest converges in its history instead; supersampling would drop it.
    if (temporalOf(desc) != Temporal::Taa)
        desc.quality.supersample = std::max(desc.quality.supersample, 2);
    desc.jpegQuality = std::max(desc.jpegQuality, 95);
    desc.jpegChroma = JpegChroma::Full444;
}

ClientMessage parseClientMessage(std::string_view text) {
    const nlohmann::json j = parseJson(text);
    if (!j.is_object()) fail("", "a message must be a JSON object");
    auto typeIt = j.find("type");
    if (typeIt == j.end()) fail("type", "missing");
    if (!typeIt->is_string()) fail("type", "must be a string");
    const std::string typeName = typeIt->get<std::string>();
    const TypeInfo* info = nullptr;
    for (const auto& t : kTypes)
        if (t.name == typeName) info = &t;
    if (!info) fail("type", "unknown message type '" + typeName.substr(0, 32) + "'");

    ClientMessage m;
    m.type = info->type;
    for (const auto& [key, value] : j.items()) {
        if (key == "type") continue;
        if (key == "seq") {
            if (!value.is_number_unsigned()) fail("seq", "must be an unsigned integer");
            m.seq = value.get<std::uint64_t>();
            m.hasSeq = true;
            continue;
        }
        if (m.type == ClientMessageType::Stream && isStreamSettingKey(key)) continue;
        bool allowed = false;
        for (auto k : info->keys) allowed = allowed || k == key;
        if (!allowed) fail(key, "not allowed in a '" + typeName + "' message");
        m.patch[key] = value;
    }
    if (m.type == ClientMessageType::Stream) {
        m.stream = parseStreamSettings(j);
        if (m.stream.empty())
            fail("fps", "missing: a 'stream' message sets fps, refine_ms, bitrate_kbps or adapt");
    }
    if (m.type != ClientMessageType::Stream && m.type != ClientMessageType::Stats &&
        m.type != ClientMessageType::Keyframe && m.type != ClientMessageType::Cut &&
        m.patch.empty())
        fail("", "a '" + typeName + "' message changes nothing");
    return m;
}

std::string_view clientMessageTypeName(ClientMessageType t) {
    for (const auto& i : kTypes)
        if (i.type == t) return i.name;
    return "patch";
}

}  // namespace bodhi::protocol
