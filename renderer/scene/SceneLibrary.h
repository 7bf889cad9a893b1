#pragma once
// Named glTF scenes, parsed by a worker thread (never the render thread) as soon as they are
// added, listed from any thread, and kept parsed up to a memory budget (least recently used go
// first; a later get() parses again). GL-free: the renderer uploads what get() returns.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "protocol/FrameRenderer.h"
#include "protocol/SceneLimits.h"
#include "renderer/scene/Scene.h"

namespace bodhi::scene {

/// Bytes a parsed scene holds in memory (vertices, indices, colours, images).
std::uint64_t sceneBytes(const Scene& scene);

/// The .gltf/.glb files of `dir` by name (file stem), sorted; a stem seen twice keeps the first
/// (.glb before .gltf) and is reported in `skipped`.
std::map<std::string, std::string> scenesInFolder(const std::string& dir,
                                                  std::vector<std::string>* skipped);

class SceneLibrary {
public:
    SceneLibrary(protocol::SceneLimits limits, std::uint64_t budgetBytes);
    ~SceneLibrary();  ///< stops the worker (a parse in progress finishes first)
    SceneLibrary(const SceneLibrary&) = delete;
    SceneLibrary& operator=(const SceneLibrary&) = delete;

    /// Registers (or replaces) `name` and queues its parse.
    void add(const std::string& name, const std::string& path);
    bool contains(const std::string& name) const;
    /// Blocks until `name` is parsed and returns it; throws SceneError for an unknown name or a
    /// file the loader refused (the loader's message).
    std::shared_ptr<const Scene> get(const std::string& name);
    /// Drops the parsed copy (e.g. once it is on the GPU); the metadata stays.
    void release(const std::string& name);
    /// Every scene, by name: state, triangles, bounds or the refusal. Any thread.
    std::vector<protocol::SceneEntry> list() const;
    const protocol::SceneLimits& limits() const { return mLimits; }
    std::uint64_t budgetBytes() const { return mBudget; }

private:
    struct Item {
        std::string path;
        std::shared_ptr<const Scene> scene;  // null when not parsed or evicted
        protocol::SceneEntry entry;
        std::uint64_t bytes = 0;
        std::uint64_t lastUse = 0;
        bool queued = false;
        int waiters = 0;  ///< get() calls waiting for this scene: the budget never evicts it then
    };
    void run();
    void evictLocked(const std::string& keep);

    const protocol::SceneLimits mLimits;
    const std::uint64_t mBudget;
    mutable std::mutex mMutex;
    std::condition_variable mWake, mDone;
    std::map<std::string, Item> mItems;
    std::deque<std::string> mQueue;
    std::uint64_t mClock = 0;
    bool mStop = false;
    std::thread mWorker;
};

}  // namespace bodhi::scene
