#pragma once
// The WebSocket stream protocol (/api/v1/stream): JSON text messages from the client, binary
// frames (a fixed little-endian header + the encoded image) and JSON text messages from the server.
// PROTOCOL.md documents the same layout for client authors.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/FrameDesc.h"

namespace bodhi::protocol {

inline constexpr std::uint16_t kStreamVersion = 4;
inline constexpr std::size_t kFrameHeaderSize = 104;
/// What version 1 sent: readers accept any header at least this long and skip what they do not
/// know (the size is in every header).
inline constexpr std::size_t kFrameHeaderSizeV1 = 64;
/// What version 2 sent: up to the bitrate, no input path.
inline constexpr std::size_t kFrameHeaderSizeV2 = 72;
/// What version 3 sent: the input path timed from the socket read, without a Read mark.
inline constexpr std::size_t kFrameHeaderSizeV3 = 100;
/// FrameHeader::flags bits.
inline constexpr std::uint32_t kFrameKey = 1u << 0;    ///< decodable alone (every image; an IDR)
inline constexpr std::uint32_t kFrameVideo = 1u << 1;  ///< one access unit of a video stream
inline constexpr std::array<char, 4> kFrameMagic{'B', 'O', 'D', 'H'};

/// The marks of an input's way through the server, in order, after the kernel received its
/// bytes (where the kernel gives no receive time, after its read): its socket read, the desc
/// changed, the frame with it submitted to the renderer, back from the GPU (pixels on the CPU),
/// encoded, in the socket's mailbox, its first byte handed to the socket, its last byte handed
/// to the kernel. /metrics has the span up to each mark from the one before
/// (bodhi_input_stage_seconds{stage=NAME}) and the whole (bodhi_input_to_socket_seconds); the
/// frame header has the marks up to WriteStart (the last is not known when the header is sent).
enum class PathMark : std::uint8_t {
    Read,
    Applied,
    Submitted,
    GpuDone,
    Encoded,
    Queued,
    WriteStart,
    Written,
};
inline constexpr std::size_t kPathMarks = 8;
inline constexpr std::array<std::string_view, kPathMarks> kPathMarkNames = {
    "read", "applied", "submitted", "gpu_done", "encoded", "queued", "write_start", "written"};
/// Marks in the header: all but Written.
inline constexpr std::size_t kHeaderPathMarks = kPathMarks - 1;
/// FrameHeader::pathUs of a frame that answers no input read off a socket (a frame of a
/// continuous stream with no new input, a still refinement, a REST PATCH).
inline constexpr std::uint32_t kNoPath = 0xffffffffu;
/// Byte offsets of the version 4 fields (version 3 had no Read mark: its six marks at 72, the
/// previous write at 96).
inline constexpr std::size_t kPathOffset = 72;
inline constexpr std::size_t kPrevWriteOffset = kPathOffset + 4 * kHeaderPathMarks;
static_assert(kPrevWriteOffset + 4 == kFrameHeaderSize);

/// Header of every binary WebSocket message. On the wire (all little-endian):
///   0 magic "BODH"   4 u16 version (4) 6 u16 header size (104) 8 u64 frame id
///  16 u64 input seq 24 u8 stage       25 u8 format            26 u16 stage count of the frame
///  28 u32 width     32 u32 height     36 f32 gpu ms           40 f32 readback ms
///  44 f32 encode ms 48 f32 render cpu ms  52 u32 payload bytes 56 u64 server time (us, steady)
///  64 u32 flags (kFrameKey, kFrameVideo)  68 u32 bitrate kbps (video: the encoder's target)
///  72 u32[7] input path: us from the kernel's receipt of the echoed input to each PathMark up
///     to WriteStart (kNoPath: no input read for this frame)
/// 100 u32 us the previous frame this socket sent took from WriteStart to Written (0: none)
struct FrameHeader {
    std::uint16_t version = kStreamVersion;
    std::uint64_t frameId = 0;
    std::uint64_t inputSeq = 0;  ///< the newest client message sequence this frame reflects
    core::Stage stage = core::Stage::Final;
    core::ImageFormat format = core::ImageFormat::Jpeg;
    std::uint16_t stageCount = 1;  ///< how many stage messages share this frame id
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    float gpuMs = 0.0f;       ///< sum of the frame's pass timings
    float readbackMs = 0.0f;  ///< GPU -> CPU pixel transfer
    float encodeMs = 0.0f;    ///< this stage's encode
    float renderCpuMs = 0.0f; ///< wall time of the whole render call
    std::uint32_t payloadSize = 0;
    std::uint64_t serverTimeUs = 0;
    std::uint32_t flags = kFrameKey;
    std::uint32_t bitrateKbps = 0;
    /// Per PathMark up to WriteStart: us after the echoed input reached the kernel (kNoPath:
    /// none read). A version 3 header had no Read mark: its path starts at the read (Read 0).
    std::array<std::uint32_t, kHeaderPathMarks> pathUs{kNoPath, kNoPath, kNoPath, kNoPath,
                                                       kNoPath, kNoPath, kNoPath};
    std::uint32_t prevWriteUs = 0;
};

std::array<std::uint8_t, kFrameHeaderSize> encodeFrameHeader(const FrameHeader& h);
/// One binary WebSocket message: the header (payloadSize set from `payload`) then the payload.
std::vector<std::uint8_t> frameMessage(FrameHeader h, std::span<const std::uint8_t> payload);
/// nullopt when the bytes are too short, the magic is wrong or a field is out of range.
std::optional<FrameHeader> decodeFrameHeader(std::span<const std::uint8_t> bytes);

/// How a session streams, beside its FrameDesc: set when it is created (REST), by PATCH and by
/// the stream message.
struct StreamSettings {
    /// 0: render only when the desc changes; else continuously at this rate (<= kMaxStreamFps).
    double fps = 0.0;
    /// Still refinement, for fps 0 only: once a view has rested this long after its frame (ms),
    /// the session sends it once more, refined (refine()); 0: off.
    double refineMs = 0.0;
    /// Video (format h264): the bitrate asked for, kbit/s; 0: defaultBitrateKbps() of the size.
    double bitrateKbps = 0.0;
    /// Link adaptation: the server lowers the bitrate (video) or the JPEG quality and scale when
    /// the socket drains slower than the frames come, and raises them again when it allows.
    bool adapt = true;
};
inline constexpr double kMaxStreamFps = 240.0;
inline constexpr double kMaxRefineMs = 10000.0;
inline constexpr double kMinBitrateKbps = 100.0;
inline constexpr double kDefaultBitrateKbps1080p = 14000.0;
inline constexpr double kMaxBitrateKbps = 200000.0;
/// The bitrate a video session gets unless it asks: 14 Mbit/s at 1920x1080, scaled by the pixel
/// count to the power 0.6 (8.6 Mbit/s at 1280x720, 3.7 at 640x360, 0.9 at 192x108), at least
/// kMinBitrateKbps. Smaller frames carry more detail a pixel, so bits do not fall as fast as
/// pixels (docs/benchmarks.md, "Video", has what 1080p gets).
double defaultBitrateKbps(int width, int height);
/// The bitrate a session asks for: its own, or the default of its size.
inline double askedBitrateKbps(const StreamSettings& s, int width, int height) {
    return s.bitrateKbps > 0.0 ? s.bitrateKbps : defaultBitrateKbps(width, height);
}

/// The stream settings an object (a REST body, a stream message) sets; an absent key is nullopt.
struct StreamSettingsPatch {
    std::optional<double> fps, refineMs, bitrateKbps;
    std::optional<bool> adapt;
    bool empty() const { return !fps && !refineMs && !bitrateKbps && !adapt; }
    void applyTo(StreamSettings& s) const {
        if (fps) s.fps = *fps;
        if (refineMs) s.refineMs = *refineMs;
        if (bitrateKbps) s.bitrateKbps = *bitrateKbps;
        if (adapt) s.adapt = *adapt;
    }
};
/// Whether `key` is one of the stream settings ("fps", "refine_ms", "bitrate_kbps", "adapt").
bool isStreamSettingKey(std::string_view key);
/// Reads the stream settings from the object `j`; other keys are the caller's. Throws
/// ValidationError with the key as its field for a value of the wrong type or out of range
/// (bitrate_kbps: 0 for the default, else [kMinBitrateKbps, kMaxBitrateKbps]).
StreamSettingsPatch parseStreamSettings(const nlohmann::json& j);

/// The refined frame of a resting view: supersampled 2x2 (unless temporal accumulation already
/// converges it) and sent as JPEG 95 with full-resolution
/// chroma, the request that meets the SSIM bound against the path-traced truth
/// (docs/accuracy.md, "Still refinement"); never below what the desc already asks. Applied after
/// quality=auto.
void refine(core::FrameDesc& desc);

/// What a client text message asks for. Every message is a JSON object with "type" and an optional
/// "seq" (unsigned); the remaining keys depend on the type.
enum class ClientMessageType : std::uint8_t {
    Camera,   ///< {"camera": {...}}
    Light,    ///< any of {"light", "point_lights", "exposure", "sky"}
    Quality,  ///< any of {"quality", "jpeg_quality"}
    Stages,   ///< {"stages": [...]} or {"stage": "..."}
    Resize,   ///< any of {"width", "height"}
    Patch,    ///< any FrameDesc field
    Stream,   ///< any of {"fps", "refine_ms", "bitrate_kbps", "adapt"}: StreamSettings
    Stats,    ///< no fields: the server answers with a stats message
    Keyframe, ///< no fields: the next video frame is an IDR (a decoder that lost its place)
    Cut,      ///< optionally {"camera"}: the view jumped; temporal history is dropped
};
inline constexpr std::size_t kClientMessageTypes = 10;

struct ClientMessage {
    ClientMessageType type = ClientMessageType::Patch;
    std::uint64_t seq = 0;
    bool hasSeq = false;
    nlohmann::json patch = nlohmann::json::object();  ///< partial FrameDesc for applyPatch()
    StreamSettingsPatch stream;                       ///< Stream only
};

/// Parses and checks the envelope (type, seq, allowed keys). The patch's own fields are checked
/// when it is applied (applyPatch), with paths relative to the message, e.g. "camera.fov_deg".
/// Throws ValidationError.
ClientMessage parseClientMessage(std::string_view text);

std::string_view clientMessageTypeName(ClientMessageType t);

}  // namespace bodhi::protocol
