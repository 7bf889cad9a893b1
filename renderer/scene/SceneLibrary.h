#pragma once
// Named glTF scenes, parsed by a worker thread (never the render thread) as soon as they are
// added, listed from any thread, and kept parsed up to a memory budget (least recently used go
// first; a later get() parses again). GL-free: the renderer uploads what get() returns.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/FrameRenderer.h"
#include "core/SceneLimits.h"
#include "renderer/scene/Scene.h"

namespace bodhi::scene {

/// Bytes a parsed scene holds in memory (vertices, indices, colours, images).
std::uint64_t sceneBytes(const Scene& scene);

/// The .gltf/.glb files of `dir` by name (file stem), sorted. Not served, each reported in
/// `skipped` as "<file>: <why>": a stem seen twice (the first wins, .glb before .gltf), a stem
/// that is not a valid scene name (core::isValidName: it could not be asked for), and a
/// symbolic link that leads outside `dir`.
std::map<std::string, std::string> scenesInFolder(const std::string& dir,
                                                  std::vector<std::string>* skipped);

/// How often list() and generation() look again at the files: every scene's modification time
/// and size, and the watched folder's contents. The looking is done on the worker.
inline constexpr double kSceneRecheckSeconds = 1.0;

class SceneLibrary {
public:
    SceneLibrary(core::SceneLimits limits, std::uint64_t budgetBytes);
    ~SceneLibrary();  ///< stops the worker (a parse in progress finishes first)
    SceneLibrary(const SceneLibrary&) = delete;
    SceneLibrary& operator=(const SceneLibrary&) = delete;

    /// Registers (or replaces) `name` and queues its parse.
    void add(const std::string& name, const std::string& path);
    /// Serves every scene of `dir` (scenesInFolder; names already added keep their file) and
    /// follows the folder: a file added appears, a removed one goes, a changed one (modification
    /// time or size) is parsed again, also after a refusal. `skipped` as in scenesInFolder.
    void watch(const std::string& dir, std::vector<std::string>* skipped = nullptr);
    bool contains(const std::string& name) const;
    /// Blocks until `name` is parsed and returns it; throws SceneError for an unknown name or a
    /// file the loader refused (the loader's message).
    std::shared_ptr<const Scene> get(const std::string& name);
    /// Drops the parsed copy (e.g. once it is on the GPU); the metadata stays.
    void release(const std::string& name);
    /// Every scene, by name: state, triangles, bounds or the refusal. Any thread. Starts a look
    /// at the files when the last one is kSceneRecheckSeconds old.
    std::vector<core::SceneEntry> list() const;
    /// Changes whenever `name` is (re)registered, e.g. because its file changed: what a cache
    /// of its upload compares. 0 for an unknown name. Starts a look at the files like list().
    std::uint64_t generation(const std::string& name) const;
    const core::SceneLimits& limits() const { return mLimits; }
    std::uint64_t budgetBytes() const { return mBudget; }

private:
    /// What says a file changed: its modification time and size (exists false: missing).
    struct FileStamp {
        std::int64_t mtimeNs = 0;
        std::uint64_t size = 0;
        bool exists = false;
        bool operator==(const FileStamp&) const = default;
    };
    static FileStamp stampOf(const std::string& path);
    struct Item {
        std::string path;
        FileStamp stamp;              // of the file when its parse began
        std::uint64_t generation = 0;  // bumped by every add()
        bool fromFolder = false;       // watched: goes when its file goes
        std::shared_ptr<const Scene> scene;  // null when not parsed or evicted
        core::SceneEntry entry;
        std::uint64_t bytes = 0;
        std::uint64_t lastUse = 0;
        bool queued = false;
        int waiters = 0;  ///< get() calls waiting for this scene: the budget never evicts it then
    };
    void run();
    void evictLocked(const std::string& keep);
    void addLocked(const std::string& name, std::string path, bool fromFolder);
    /// Asks the worker to look at the files when the last look is old enough (mutex held).
    void pokeLocked() const;
    /// On the worker, mutex released around the file system: applies what changed.
    void recheck(std::unique_lock<std::mutex>& lock);

    const core::SceneLimits mLimits;
    const std::uint64_t mBudget;
    mutable std::mutex mMutex;
    mutable std::condition_variable mWake, mDone;
    std::map<std::string, Item> mItems;
    std::deque<std::string> mQueue;
    std::uint64_t mClock = 0;
    std::uint64_t mGenerations = 0;
    std::string mFolder;  ///< watched by watch(); empty: none
    mutable std::chrono::steady_clock::time_point mLastCheck{};
    mutable bool mCheckDue = false;
    bool mStop = false;
    std::thread mWorker;
};

}  // namespace bodhi::scene
