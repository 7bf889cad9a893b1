#include "codec/Video.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <string_view>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/error.h>
#include <libavutil/frame.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
}

#include "codec/ImageCodec.h"

namespace bodhi::codec::video {
namespace {

std::string avError(int err) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(err, buf, sizeof buf);
    return buf;
}

void quietLibav() {
    // libavcodec and libx264 log through av_log to stderr (CPU flags and settings for every
    // encoder opened; NVENC's probe failing on a GPU without an encoder): raw lines that would
    // break the server's JSON log. Every failure comes back as an error code, which the callers
    // report with its av_strerror text, so av_log is silenced.
    static std::once_flag once;
    std::call_once(once, [] { av_log_set_level(AV_LOG_QUIET); });
}

struct ContextDeleter {
    void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameDeleter {
    void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketDeleter {
    void operator()(AVPacket* p) const { av_packet_free(&p); }
};
using ContextPtr = std::unique_ptr<AVCodecContext, ContextDeleter>;
using FramePtr = std::unique_ptr<AVFrame, FrameDeleter>;
using PacketPtr = std::unique_ptr<AVPacket, PacketDeleter>;

/// Rate control for a stream that must never queue: the decoder's buffer holds a few frames'
/// worth of bits, so no frame (an IDR included) is much larger than the link drains in ~130 ms.
/// libx264 codes at constant quality under that cap (bit_rate 0: CRF), NVENC at the bitrate.
void setRate(AVCodecContext* c, int kbps, double fps, bool constantQuality) {
    const std::int64_t bps = std::int64_t(std::max(kbps, 1)) * 1000;
    c->bit_rate = constantQuality ? 0 : bps;
    c->rc_max_rate = bps;
    c->rc_buffer_size = int(std::min<std::int64_t>(
        bps * 4 / std::max<std::int64_t>(1, std::llround(fps)), std::int64_t(1) << 30));
}

/// Opens `name` for `cfg`, or returns null with the reason in `error`.
ContextPtr openEncoder(const char* name, const EncoderConfig& cfg, std::string& error) {
    quietLibav();
    const AVCodec* codec = avcodec_find_encoder_by_name(name);
    if (!codec) {
        error = std::string(name) + " is not in this libavcodec";
        return nullptr;
    }
    ContextPtr c(avcodec_alloc_context3(codec));
    if (!c) {
        error = "out of memory";
        return nullptr;
    }
    const double fps = std::clamp(cfg.fps > 0 ? cfg.fps : 30.0, 1.0, 240.0);
    c->width = cfg.width;
    c->height = cfg.height;
    c->pix_fmt = AV_PIX_FMT_NV12;
    c->framerate = av_d2q(fps, 1000);
    c->time_base = av_inv_q(c->framerate);
    c->max_b_frames = 0;
    // Key frames only when asked (a new watcher, a resize, a client's request): over TCP nothing
    // is lost that a periodic one would repair, and each costs several P-frames' bits.
    c->gop_size = 1 << 30;
    c->color_primaries = AVCOL_PRI_BT709;
    c->color_trc = AVCOL_TRC_IEC61966_2_1;  // the frames are sRGB-encoded
    c->colorspace = AVCOL_SPC_BT709;
    c->color_range = AVCOL_RANGE_MPEG;
    const bool nvenc = std::string_view(name) == "h264_nvenc";
    setRate(c.get(), cfg.bitrateKbps, fps, !nvenc);
    if (nvenc) {
        av_opt_set(c->priv_data, "preset", "p1", 0);
        av_opt_set(c->priv_data, "tune", "ull", 0);
        av_opt_set(c->priv_data, "rc", "cbr", 0);
        av_opt_set_int(c->priv_data, "zerolatency", 1, 0);
        av_opt_set_int(c->priv_data, "delay", 0, 0);
    } else {
        c->thread_count = std::max(cfg.threads, 0);
        av_opt_set(c->priv_data, "preset", cfg.preset.c_str(), 0);
        av_opt_set_double(c->priv_data, "crf", double(cfg.crf), 0);
        // No look-ahead, no frame threads, slices in parallel instead: one frame in, one out.
        av_opt_set(c->priv_data, "tune", "zerolatency", 0);
        if (!cfg.x264Params.empty())
            av_opt_set(c->priv_data, "x264-params", cfg.x264Params.c_str(), 0);
    }
    av_opt_set_int(c->priv_data, "forced-idr", 1, 0);
    if (int err = avcodec_open2(c.get(), codec, nullptr); err < 0) {
        error = std::string(name) + ": " + avError(err);
        return nullptr;
    }
    return c;
}

}  // namespace

const EncoderChoice& encoderChoice() {
    static const EncoderChoice choice = [] {
        EncoderChoice c;
        EncoderConfig probe;
        probe.width = 256;
        probe.height = 144;
        std::string nvencError;
        if (openEncoder("h264_nvenc", probe, nvencError)) {
            c.name = "h264_nvenc";
            c.hardware = true;
            c.note = "NVENC opened a session";
            return c;
        }
        std::string x264Error;
        if (openEncoder("libx264", probe, x264Error)) {
            c.name = "libx264";
            c.note = "no hardware encoder (" + nvencError + ")";
            return c;
        }
        c.note = "no H.264 encoder: " + nvencError + "; " + x264Error;
        return c;
    }();
    return choice;
}

namespace {

// libavcodec opens libx264 with an option x264 does not know, only logging a warning that
// names it: the probe below listens for those lines.
std::mutex gProbeLogMutex;
std::string* gProbeLog = nullptr;

void probeLogLine(void*, int level, const char* fmt, va_list args) {
    if (level > AV_LOG_WARNING || !gProbeLog) return;
    char line[512];
    std::vsnprintf(line, sizeof line, fmt, args);
    std::string_view text(line);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.remove_suffix(1);
    if (text.find("option") == std::string_view::npos) return;
    if (!gProbeLog->empty()) *gProbeLog += "; ";
    *gProbeLog += text;
}

}  // namespace

std::string x264OptionsError(const std::string& preset, const std::string& params) {
    EncoderConfig probe;
    probe.width = 64;
    probe.height = 64;
    probe.preset = preset;
    probe.x264Params = params;
    probe.threads = 1;
    quietLibav();
    std::lock_guard lock(gProbeLogMutex);
    std::string logged, error;
    gProbeLog = &logged;
    av_log_set_callback(probeLogLine);
    av_log_set_level(AV_LOG_WARNING);
    const bool opened = openEncoder("libx264", probe, error) != nullptr;
    av_log_set_level(AV_LOG_QUIET);
    av_log_set_callback(av_log_default_callback);
    gProbeLog = nullptr;
    if (!logged.empty()) return logged;
    if (!opened) return error.empty() ? "libx264 did not open" : error;
    return "";
}

struct Encoder::Impl {
    EncoderConfig config;
    ContextPtr context;
    FramePtr frame{av_frame_alloc()};
    PacketPtr packet{av_packet_alloc()};
    std::string name;
    bool hardware = false;
    std::int64_t pts = 0;
};

Encoder::Encoder(const EncoderConfig& config) : mImpl(std::make_unique<Impl>()) {
    if (!yuv::fits420(config.width, config.height))
        throw CodecError("H.264 4:2:0 needs an even width and height, not " +
                         std::to_string(config.width) + "x" + std::to_string(config.height));
    mImpl->config = config;
    const EncoderChoice& choice = encoderChoice();
    std::string error;
    if (config.allowHardware && choice.hardware) {
        mImpl->context = openEncoder("h264_nvenc", config, error);
        mImpl->hardware = mImpl->context != nullptr;
    }
    if (!mImpl->context) mImpl->context = openEncoder("libx264", config, error);
    if (!mImpl->context) throw CodecError("no H.264 encoder: " + error);
    mImpl->name = mImpl->hardware ? "h264_nvenc" : "libx264";
    if (!mImpl->frame || !mImpl->packet) throw CodecError("out of memory");
}

Encoder::~Encoder() = default;

AccessUnit Encoder::encode(std::span<const std::uint8_t> nv12, bool key) {
    Impl& m = *mImpl;
    const auto layout = yuv::Nv12Layout::of(m.config.width, m.config.height);
    if (nv12.size() < layout.bytes()) throw CodecError("NV12 frame smaller than its layout");
    AVFrame* f = m.frame.get();
    av_frame_unref(f);
    f->format = AV_PIX_FMT_NV12;
    f->width = m.config.width;
    f->height = m.config.height;
    // Not reference-counted: libavcodec copies the planes before this returns, so the caller's
    // memory (lent readback memory) is free again as soon as encode() is.
    f->data[0] = const_cast<std::uint8_t*>(nv12.data());
    f->data[1] = const_cast<std::uint8_t*>(nv12.data() + layout.lumaBytes());
    f->linesize[0] = f->linesize[1] = layout.stride;
    f->pts = m.pts++;
    f->pict_type = key ? AV_PICTURE_TYPE_I : AV_PICTURE_TYPE_NONE;
    if (int err = avcodec_send_frame(m.context.get(), f); err < 0)
        throw CodecError(m.name + ": " + avError(err));
    AccessUnit au;
    for (;;) {
        const int err = avcodec_receive_packet(m.context.get(), m.packet.get());
        if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) break;
        if (err < 0) throw CodecError(m.name + ": " + avError(err));
        au.bytes.insert(au.bytes.end(), m.packet->data, m.packet->data + m.packet->size);
        au.key = au.key || (m.packet->flags & AV_PKT_FLAG_KEY) != 0;
        av_packet_unref(m.packet.get());
    }
    return au;
}

void Encoder::setBitrateKbps(int kbps) {
    if (kbps == bitrateKbps()) return;
    // libx264 and NVENC reconfigure their rate control when these change between frames.
    setRate(mImpl->context.get(), kbps, av_q2d(mImpl->context->framerate), !mImpl->hardware);
}

int Encoder::bitrateKbps() const { return int(mImpl->context->rc_max_rate / 1000); }
int Encoder::width() const {
    return mImpl->config.width;
}
int Encoder::height() const {
    return mImpl->config.height;
}
const std::string& Encoder::name() const {
    return mImpl->name;
}
bool Encoder::hardware() const {
    return mImpl->hardware;
}

struct Decoder::Impl {
    ContextPtr context;
    FramePtr frame{av_frame_alloc()};
    PacketPtr packet{av_packet_alloc()};
    std::vector<std::uint8_t> chroma;  ///< planar Cb, Cr interleaved for yuv::nv12ToRgba
};

Decoder::Decoder() : mImpl(std::make_unique<Impl>()) {
    quietLibav();
    const AVCodec* codec = avcodec_find_decoder(AV_CODEC_ID_H264);
    if (!codec) throw CodecError("no H.264 decoder in this libavcodec");
    mImpl->context.reset(avcodec_alloc_context3(codec));
    if (!mImpl->context || !mImpl->frame || !mImpl->packet) throw CodecError("out of memory");
    mImpl->context->thread_count = 1;  // frame threads would hold pictures back
    mImpl->context->flags |= AV_CODEC_FLAG_LOW_DELAY;
    if (int err = avcodec_open2(mImpl->context.get(), codec, nullptr); err < 0)
        throw CodecError("h264 decoder: " + avError(err));
}

Decoder::~Decoder() = default;

std::optional<DecodedFrame> Decoder::decode(std::span<const std::uint8_t> au) {
    Impl& m = *mImpl;
    if (av_new_packet(m.packet.get(), int(au.size())) < 0) throw CodecError("out of memory");
    std::copy(au.begin(), au.end(), m.packet->data);
    const int sent = avcodec_send_packet(m.context.get(), m.packet.get());
    av_packet_unref(m.packet.get());
    if (sent < 0) throw CodecError("h264 decode: " + avError(sent));
    const int got = avcodec_receive_frame(m.context.get(), m.frame.get());
    if (got == AVERROR(EAGAIN)) return std::nullopt;
    if (got < 0) throw CodecError("h264 decode: " + avError(got));
    const AVFrame* f = m.frame.get();
    if (f->format != AV_PIX_FMT_YUV420P || f->decode_error_flags != 0 ||
        (f->flags & AV_FRAME_FLAG_CORRUPT)) {
        av_frame_unref(m.frame.get());
        throw CodecError("h264 decode: corrupt or unexpected picture");
    }
    DecodedFrame out;
    out.width = f->width;
    out.height = f->height;
    out.key = f->key_frame != 0;
    const int cw = (f->width + 1) / 2, ch = (f->height + 1) / 2;
    m.chroma.resize(std::size_t(cw) * 2 * ch);
    for (int y = 0; y < ch; ++y)
        for (int x = 0; x < cw; ++x) {
            m.chroma[(std::size_t(y) * cw + x) * 2] =
                f->data[1][std::size_t(y) * f->linesize[1] + x];
            m.chroma[(std::size_t(y) * cw + x) * 2 + 1] =
                f->data[2][std::size_t(y) * f->linesize[2] + x];
        }
    auto plane = [&](int i, int w, int h, std::vector<std::uint8_t>& dst) {
        dst.resize(std::size_t(w) * h);
        for (int y = 0; y < h; ++y)
            std::copy_n(f->data[i] + std::size_t(y) * f->linesize[i], w, dst.data() + std::size_t(y) * w);
    };
    plane(0, f->width, f->height, out.y);
    plane(1, cw, ch, out.cb);
    plane(2, cw, ch, out.cr);
    out.rgba8.resize(std::size_t(f->width) * f->height * 4);
    yuv::nv12ToRgba(f->data[0], f->linesize[0], m.chroma.data(), cw * 2, f->width, f->height,
                    out.rgba8);
    av_frame_unref(m.frame.get());
    return out;
}

bool containsIdr(std::span<const std::uint8_t> au) {
    for (std::size_t i = 0; i + 3 < au.size(); ++i)
        if (au[i] == 0 && au[i + 1] == 0 && au[i + 2] == 1 && (au[i + 3] & 0x1f) == 5) return true;
    return false;
}

}  // namespace bodhi::codec::video
