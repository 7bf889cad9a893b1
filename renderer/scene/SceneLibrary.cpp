#include "renderer/scene/SceneLibrary.h"

#include "renderer/scene/Lod.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace bodhi::scene {
namespace fs = std::filesystem;

std::uint64_t sceneBytes(const Scene& s) {
    std::uint64_t b = s.vertices.size() * sizeof(Vertex) + s.indices.size() * 4 +
                      s.colors.size() * sizeof(glm::vec4);
    for (const auto& img : s.images) b += img.rgba8.size();
    return b;
}

std::map<std::string, std::string> scenesInFolder(const std::string& dir,
                                                  std::vector<std::string>* skipped) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const auto ext = e.path().extension();
        if (e.is_regular_file(ec) && (ext == ".glb" || ext == ".gltf")) files.push_back(e.path());
    }
    if (ec) throw SceneError(dir + ": cannot list the scene folder: " + ec.message());
    // .glb sorts before .gltf, so it wins a name clash.
    std::sort(files.begin(), files.end());
    std::map<std::string, std::string> out;
    for (const auto& f : files) {
        const std::string name = f.stem().string();
        if (!out.emplace(name, f.string()).second && skipped) skipped->push_back(f.string());
    }
    return out;
}

SceneLibrary::SceneLibrary(protocol::SceneLimits limits, std::uint64_t budgetBytes)
    : mLimits(limits), mBudget(budgetBytes), mWorker([this] { run(); }) {}

SceneLibrary::~SceneLibrary() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
    }
    mWake.notify_all();
    mWorker.join();
}

void SceneLibrary::add(const std::string& name, const std::string& path) {
    {
        std::lock_guard lock(mMutex);
        Item& it = mItems[name];
        const int waiters = it.waiters;  // a get() of the old file keeps waiting for the new one
        it = Item{};
        it.waiters = waiters;
        it.path = path;
        it.entry.name = name;
        it.entry.state = "loading";
        it.queued = true;
        mQueue.push_back(name);
    }
    mWake.notify_all();
}

bool SceneLibrary::contains(const std::string& name) const {
    std::lock_guard lock(mMutex);
    return mItems.count(name) > 0;
}

std::shared_ptr<const Scene> SceneLibrary::get(const std::string& name) {
    std::unique_lock lock(mMutex);
    auto found = mItems.find(name);
    if (found == mItems.end()) throw SceneError("unknown scene '" + name + "'");
    Item& it = found->second;
    // Waits until the scene is parsed (asking for a parse whenever it is neither there nor
    // queued: evicted earlier). While this call waits the budget does not evict the scene, so
    // another parse finishing between the notify and this thread's wake cannot take it away.
    ++it.waiters;
    while (!it.scene && it.entry.state != "refused" && !mStop) {
        if (!it.queued) {
            it.queued = true;
            mQueue.push_front(name);  // ahead of the prefetching queue
            mWake.notify_all();
        }
        mDone.wait(lock);
    }
    --it.waiters;
    if (!it.scene)
        throw SceneError(it.entry.error.empty() ? name + ": not loaded" : it.entry.error);
    it.lastUse = ++mClock;
    return it.scene;
}

void SceneLibrary::release(const std::string& name) {
    std::lock_guard lock(mMutex);
    if (auto it = mItems.find(name); it != mItems.end()) it->second.scene.reset();
}

std::vector<protocol::SceneEntry> SceneLibrary::list() const {
    std::lock_guard lock(mMutex);
    std::vector<protocol::SceneEntry> out;
    for (const auto& [name, it] : mItems) out.push_back(it.entry);
    return out;
}

void SceneLibrary::evictLocked(const std::string& keep) {
    for (;;) {
        std::uint64_t held = 0;
        Item* oldest = nullptr;
        for (auto& [name, it] : mItems) {
            if (!it.scene) continue;
            held += it.bytes;
            if (name != keep && it.waiters == 0 && (!oldest || it.lastUse < oldest->lastUse))
                oldest = &it;
        }
        if (held <= mBudget || !oldest) return;
        oldest->scene.reset();
    }
}

void SceneLibrary::run() {
    std::unique_lock lock(mMutex);
    for (;;) {
        mWake.wait(lock, [&] { return mStop || !mQueue.empty(); });
        if (mStop) break;
        const std::string name = mQueue.front();
        mQueue.pop_front();
        auto found = mItems.find(name);
        if (found == mItems.end() || !found->second.queued) continue;
        const std::string path = found->second.path;
        lock.unlock();
        std::shared_ptr<const Scene> parsed;
        std::string error;
        try {
            // Levels of detail are built here too: on the worker, never on the render thread.
            Scene loaded = loadGltf(path, mLimits);
            buildLods(loaded);
            parsed = std::make_shared<const Scene>(std::move(loaded));
        } catch (const std::exception& e) {  // SceneError, or bad_alloc past the limits
            error = e.what();
        }
        lock.lock();
        found = mItems.find(name);
        if (found == mItems.end() || found->second.path != path) continue;  // replaced meanwhile
        Item& it = found->second;
        it.queued = false;
        if (parsed) {
            it.scene = parsed;
            it.bytes = sceneBytes(*parsed);
            it.lastUse = ++mClock;
            it.entry.state = "ready";
            it.entry.triangles = parsed->triangleCount();
            for (int k = 0; k < 3; ++k) {
                it.entry.boundsMin[k] = parsed->bounds.min[k];
                it.entry.boundsMax[k] = parsed->bounds.max[k];
            }
            it.entry.bytes = it.bytes;
            evictLocked(name);
        } else {
            it.entry.state = "refused";
            it.entry.error = error;
        }
        mDone.notify_all();
    }
    mDone.notify_all();
}

}  // namespace bodhi::scene
