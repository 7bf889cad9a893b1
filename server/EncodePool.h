#pragma once
// A small fixed thread pool for image encoding, so JPEG never runs on the render thread (which
// would stall the GPU) or on an I/O thread (which would stall every socket it serves).
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "protocol/FrameDesc.h"
#include "protocol/FrameImage.h"

namespace bodhi::server {

class EncodePool {
public:
    explicit EncodePool(int threads);
    ~EncodePool();
    EncodePool(const EncodePool&) = delete;
    EncodePool& operator=(const EncodePool&) = delete;

    void post(std::function<void()> job);
    /// Finishes the running jobs, drops the queued ones, joins. Idempotent.
    void stop();
    std::size_t queued() const;

private:
    void run();
    mutable std::mutex mMutex;
    std::condition_variable mCv;
    std::deque<std::function<void()>> mJobs;
    std::vector<std::thread> mThreads;
    bool mStop = false;
};

/// Encodes one stage in the desc's format. Throws codec::CodecError.
std::vector<std::uint8_t> encodeStage(const protocol::StageImage& s, protocol::ImageFormat format,
                                      int jpegQuality);

}  // namespace bodhi::server
