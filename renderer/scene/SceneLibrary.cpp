#include "renderer/scene/SceneLibrary.h"

#include "renderer/scene/Lod.h"

#include "core/Validate.h"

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
    const fs::path root = fs::weakly_canonical(dir, ec);
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const auto ext = e.path().extension();
        std::error_code fileEc;
        if (!(ext == ".glb" || ext == ".gltf") || !e.is_regular_file(fileEc)) continue;
        if (e.is_symlink(fileEc)) {
            // Served files stay inside the folder: a link may only lead to another file in it.
            const fs::path target = fs::weakly_canonical(e.path(), fileEc);
            const auto rel = target.lexically_relative(root);
            if (fileEc || rel.empty() || *rel.begin() == "..") {
                if (skipped)
                    skipped->push_back(e.path().filename().string() +
                                       ": a symbolic link that leads outside the scene folder");
                continue;
            }
        }
        files.push_back(e.path());
    }
    if (ec)
        throw SceneError(fs::path(dir).filename().string() +
                         ": cannot list the scene folder: " + ec.message());
    // .glb sorts before .gltf, so it wins a name clash.
    std::sort(files.begin(), files.end());
    std::map<std::string, std::string> out;
    for (const auto& f : files) {
        const std::string name = f.stem().string();
        const std::string file = f.filename().string();
        if (!core::isValidName(name)) {
            if (skipped)
                skipped->push_back(file + ": '" + name +
                                   "' is not a scene name (1 to 128 letters, digits, '_', '-', "
                                   "'.'), so it could not be asked for");
            continue;
        }
        if (!out.emplace(name, f.string()).second && skipped)
            skipped->push_back(file + ": another file has the same name");
    }
    return out;
}

namespace {
/// A loader message with the scene's folder taken out: errors reach clients, who need the file
/// name, not where the server keeps it.
std::string withoutFolder(std::string message, const std::string& path) {
    const std::string folder = fs::path(path).parent_path().string();
    if (folder.empty()) return message;
    for (const std::string& prefix : {folder + "/", folder}) {
        for (auto at = message.find(prefix); at != std::string::npos; at = message.find(prefix, at))
            message.erase(at, prefix.size());
    }
    return message;
}
}  // namespace

SceneLibrary::FileStamp SceneLibrary::stampOf(const std::string& path) {
    std::error_code ec;
    FileStamp s;
    const auto size = fs::file_size(path, ec);
    if (ec) return s;
    const auto time = fs::last_write_time(path, ec);
    if (ec) return s;
    s.exists = true;
    s.size = size;
    s.mtimeNs =
        std::chrono::duration_cast<std::chrono::nanoseconds>(time.time_since_epoch()).count();
    return s;
}

SceneLibrary::SceneLibrary(core::SceneLimits limits, std::uint64_t budgetBytes)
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
        addLocked(name, path, false);
    }
    mWake.notify_all();
}

void SceneLibrary::addLocked(const std::string& name, std::string path, bool fromFolder) {
    Item& it = mItems[name];
    const int waiters = it.waiters;  // a get() of the old file keeps waiting for the new one
    it = Item{};
    it.waiters = waiters;
    it.path = std::move(path);  // by value: a caller may pass this item's own path
    it.generation = ++mGenerations;
    it.fromFolder = fromFolder;
    it.entry.name = name;
    it.entry.state = "loading";
    it.queued = true;
    mQueue.push_back(name);
}

void SceneLibrary::watch(const std::string& dir, std::vector<std::string>* skipped) {
    const auto files = scenesInFolder(dir, skipped);
    {
        std::lock_guard lock(mMutex);
        mFolder = dir;
        mLastCheck = std::chrono::steady_clock::now();
        for (const auto& [name, path] : files)
            if (!mItems.count(name)) addLocked(name, path, true);
    }
    mWake.notify_all();
}

void SceneLibrary::pokeLocked() const {
    const auto now = std::chrono::steady_clock::now();
    if (mCheckDue || now - mLastCheck < std::chrono::duration<double>(kSceneRecheckSeconds)) return;
    mCheckDue = true;
    mLastCheck = now;
    mWake.notify_all();
}

std::uint64_t SceneLibrary::generation(const std::string& name) const {
    std::lock_guard lock(mMutex);
    pokeLocked();
    auto it = mItems.find(name);
    return it == mItems.end() ? 0 : it->second.generation;
}

void SceneLibrary::recheck(std::unique_lock<std::mutex>& lock) {
    mCheckDue = false;
    std::vector<std::pair<std::string, std::string>> known;
    for (const auto& [name, it] : mItems) known.emplace_back(name, it.path);
    const std::string folder = mFolder;
    lock.unlock();
    std::map<std::string, FileStamp> stamps;
    for (const auto& [name, path] : known) stamps[name] = stampOf(path);
    std::map<std::string, std::string> files;
    bool listed = false;
    if (!folder.empty()) {
        try {
            files = scenesInFolder(folder, nullptr);
            listed = true;
        } catch (const SceneError&) {
            // The folder itself went away: keep serving what was parsed, look again later.
        }
    }
    lock.lock();
    bool queued = false;
    for (auto i = mItems.begin(); i != mItems.end();) {
        Item& it = i->second;
        auto st = stamps.find(i->first);
        const bool gone = listed && it.fromFolder && !files.count(i->first);
        if (gone && it.waiters == 0) {
            i = mItems.erase(i);
            continue;
        }
        // Parsed (or refused) from a file that has changed since: parse it again.
        if (st != stamps.end() && !it.queued && st->second != it.stamp) {
            addLocked(i->first, it.path, it.fromFolder);
            queued = true;
        }
        ++i;
    }
    for (const auto& [name, path] : files)
        if (!mItems.count(name)) {
            addLocked(name, path, true);
            queued = true;
        }
    if (queued) mWake.notify_all();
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

std::vector<core::SceneEntry> SceneLibrary::list() const {
    std::lock_guard lock(mMutex);
    pokeLocked();
    std::vector<core::SceneEntry> out;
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
        mWake.wait(lock, [&] { return mStop || mCheckDue || !mQueue.empty(); });
        if (mStop) break;
        if (mCheckDue) {
            recheck(lock);
            if (mStop) break;
            if (mQueue.empty()) continue;
        }
        const std::string name = mQueue.front();
        mQueue.pop_front();
        auto found = mItems.find(name);
        if (found == mItems.end() || !found->second.queued) continue;
        const std::string path = found->second.path;
        const std::uint64_t generation = found->second.generation;
        lock.unlock();
        // Stamped before reading: a write during the parse shows as a change at the next look.
        const FileStamp stamp = stampOf(path);
        std::shared_ptr<const Scene> parsed;
        std::uint64_t triangles = 0;
        std::string error;
        try {
            Scene loaded = loadGltf(path, mLimits);
            triangles = loaded.triangleCount();  // what is drawn, before the levels of detail
            // Levels of detail are built here too: on the worker, never on the render thread.
            buildLods(loaded);
            parsed = std::make_shared<const Scene>(std::move(loaded));
        } catch (const std::exception& e) {  // SceneError, or bad_alloc past the limits
            error = withoutFolder(e.what(), path);
        }
        lock.lock();
        found = mItems.find(name);
        if (found == mItems.end() || found->second.generation != generation)
            continue;  // replaced meanwhile
        Item& it = found->second;
        it.queued = false;
        it.stamp = stamp;
        if (parsed) {
            it.scene = parsed;
            it.bytes = sceneBytes(*parsed);
            it.lastUse = ++mClock;
            it.entry.state = "ready";
            it.entry.triangles = triangles;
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
