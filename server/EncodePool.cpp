#include "server/EncodePool.h"

#include "codec/ImageCodec.h"

namespace bodhi::server {

EncodePool::EncodePool(int threads) {
    for (int i = 0; i < threads; ++i) mThreads.emplace_back([this] { run(); });
}

EncodePool::~EncodePool() { stop(); }

void EncodePool::post(std::function<void()> job) {
    {
        std::lock_guard lock(mMutex);
        if (mStop) return;
        mJobs.push_back(std::move(job));
    }
    mCv.notify_one();
}

void EncodePool::stop() {
    std::deque<std::function<void()>> dropped;
    {
        std::lock_guard lock(mMutex);
        mStop = true;
        dropped.swap(mJobs);
    }
    mCv.notify_all();
    for (auto& t : mThreads)
        if (t.joinable()) t.join();
    // `dropped` dies here, outside the lock: its captures may own connections.
}

std::size_t EncodePool::queued() const {
    std::lock_guard lock(mMutex);
    return mJobs.size();
}

void EncodePool::run() {
    for (;;) {
        std::function<void()> job;
        {
            std::unique_lock lock(mMutex);
            mCv.wait(lock, [&] { return mStop || !mJobs.empty(); });
            if (mStop) return;
            job = std::move(mJobs.front());
            mJobs.pop_front();
        }
        job();  // jobs catch their own errors: a throw here would end the process
    }
}

std::vector<std::uint8_t> encodeStage(const protocol::StageImage& s, protocol::ImageFormat format,
                                      int jpegQuality) {
    using protocol::ImageFormat;
    switch (format) {
        case ImageFormat::Png: return codec::encodePng(s.rgba8, s.width, s.height);
        case ImageFormat::Exr: return codec::encodeExr(s.rgba32f, s.width, s.height);
        case ImageFormat::Jpeg: break;
    }
    return codec::encodeJpeg(s.rgba8, s.width, s.height, jpegQuality);
}

}  // namespace bodhi::server
