#pragma once
// LRU of recently encoded REST frames keyed by the FrameDesc hash: a dashboard polling the same
// view costs one render, not one per request. Bounded by entry count and total bytes.
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace bodhi::server {

struct CachedFrame {
    std::string contentType;
    std::string body;
    std::vector<std::pair<std::string, std::string>> headers;  ///< timing headers of the render
};

class FrameCache {
public:
    FrameCache(std::size_t maxEntries, std::size_t maxBytes)
        : mMaxEntries(maxEntries), mMaxBytes(maxBytes) {}

    std::shared_ptr<const CachedFrame> find(std::uint64_t key) {
        std::lock_guard lock(mMutex);
        auto it = mIndex.find(key);
        if (it == mIndex.end()) return nullptr;
        mLru.splice(mLru.begin(), mLru, it->second);
        return it->second->second;
    }

    void put(std::uint64_t key, std::shared_ptr<const CachedFrame> frame) {
        std::lock_guard lock(mMutex);
        if (mMaxEntries == 0 || frame->body.size() > mMaxBytes) return;
        if (auto it = mIndex.find(key); it != mIndex.end()) {
            mBytes -= it->second->second->body.size();
            mLru.erase(it->second);
            mIndex.erase(it);
        }
        mBytes += frame->body.size();
        mLru.emplace_front(key, std::move(frame));
        mIndex[key] = mLru.begin();
        while (mLru.size() > mMaxEntries || mBytes > mMaxBytes) {
            mBytes -= mLru.back().second->body.size();
            mIndex.erase(mLru.back().first);
            mLru.pop_back();
        }
    }

    std::size_t size() const {
        std::lock_guard lock(mMutex);
        return mLru.size();
    }

private:
    using Entry = std::pair<std::uint64_t, std::shared_ptr<const CachedFrame>>;
    mutable std::mutex mMutex;
    std::list<Entry> mLru;
    std::unordered_map<std::uint64_t, std::list<Entry>::iterator> mIndex;
    std::size_t mMaxEntries;
    std::size_t mMaxBytes;
    std::size_t mBytes = 0;
};

}  // namespace bodhi::server
