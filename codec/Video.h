#pragma once
// H.264 through libavcodec: one encoder per stream, one frame in and one access unit out (no
// B-frames, no look-ahead), Annex B with SPS/PPS in front of every IDR so a decoder can start at
// any key frame. NVENC (h264_nvenc) where the GPU has a video encoder, else libx264. A decoder
// for tests and measurements. No GL, no HTTP; libavcodec stays inside Video.cpp.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "codec/Yuv.h"

namespace bodhi::codec::video {

struct EncoderConfig {
    int width = 0;   ///< even
    int height = 0;  ///< even
    /// The frame rate rate control plans for (frames come when they come; this only spreads
    /// the bit budget).
    double fps = 30.0;
    /// The most the stream may take (libx264: the cap on a constant-quality stream, so a view at
    /// rest costs next to nothing; NVENC: its constant bitrate).
    int bitrateKbps = 8000;
    /// libx264 constant quality (CRF) under that cap: lower is better and larger.
    int crf = 20;
    /// libx264 speed preset (ultrafast ... medium); NVENC takes its own lowest-latency preset.
    std::string preset = "superfast";
    /// More libx264 options after the preset, as x264's --x264-params takes them
    /// ("key=value:key=value"; empty: the preset's own). NVENC ignores them.
    std::string x264Params;
    /// libx264 slice threads per encoder (0: libx264's own choice).
    int threads = 4;
    bool allowHardware = true;
};

/// One H.264 access unit: every NAL unit of one frame, Annex B (start codes).
struct AccessUnit {
    std::vector<std::uint8_t> bytes;
    bool key = false;  ///< an IDR: decodable without anything before it
};

/// Which encoder a new stream gets here, found once per process by opening a small NVENC session
/// (a codec name in libavcodec says nothing about the GPU: a compute GPU with the driver's
/// encode library but no encoder engine fails that open).
struct EncoderChoice {
    std::string name;       ///< "h264_nvenc" or "libx264"; empty: no H.264 encoder at all
    bool hardware = false;  ///< NVENC
    std::string note;       ///< why (e.g. the error NVENC gave)
};
const EncoderChoice& encoderChoice();

/// Why libx264 would not open with `preset` and these options ("" when it would): a small
/// encoder opened once, so that a bad option is refused where it is given, not at a stream.
std::string x264OptionsError(const std::string& preset, const std::string& params);

class Encoder {
public:
    /// Throws CodecError (ImageCodec.h) when no encoder opens at this size.
    explicit Encoder(const EncoderConfig& config);
    ~Encoder();
    Encoder(const Encoder&) = delete;
    Encoder& operator=(const Encoder&) = delete;

    /// Encodes one NV12 frame laid out as yuv::Nv12Layout::of(width, height) says. `key` forces an
    /// IDR. Throws CodecError.
    AccessUnit encode(std::span<const std::uint8_t> nv12, bool key);
    /// Takes effect from the next frame (rate control is reconfigured in place, no IDR).
    void setBitrateKbps(int kbps);
    int bitrateKbps() const;
    int width() const;
    int height() const;
    const std::string& name() const;
    bool hardware() const;

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

struct DecodedFrame {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba8;  ///< BT.709 limited range converted back (yuv::nv12ToRgba)
    /// The decoded planes as they are, tightly packed: Y (width x height), Cb and Cr (half each way).
    std::vector<std::uint8_t> y, cb, cr;
    bool key = false;
};

/// Software H.264 decoder (libavcodec), low delay: each access unit in, its picture out.
class Decoder {
public:
    Decoder();
    ~Decoder();
    Decoder(const Decoder&) = delete;
    Decoder& operator=(const Decoder&) = delete;
    /// nullopt when the unit decodes to no picture; throws CodecError on corrupt data.
    std::optional<DecodedFrame> decode(std::span<const std::uint8_t> accessUnit);

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// Whether an access unit holds an IDR slice (NAL type 5).
bool containsIdr(std::span<const std::uint8_t> accessUnit);

}  // namespace bodhi::codec::video
