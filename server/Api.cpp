#include "server/Api.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "codec/Video.h"
#include "core/AutoQualityTable.h"
#include "core/Knobs.h"
#include "core/Version.h"
#include "protocol/Json.h"
#include "protocol/Schema.h"
#include "protocol/Stream.h"

namespace bodhi::server {
namespace embedded {
std::string_view shaderSource(std::string_view fileName);  // cmake/EmbedShaders.cmake
}

using core::FrameDesc;
namespace fs = std::filesystem;

namespace {

/// True when an If-None-Match header names `etag` (or is "*"). Weak validators compare equal:
/// the image for a desc hash is the same bytes or an equivalent re-render.
bool etagMatches(std::string_view header, std::string_view etag) {
    while (!header.empty()) {
        const auto comma = header.find(',');
        std::string_view t = header.substr(0, comma);
        header = comma == std::string_view::npos ? std::string_view{} : header.substr(comma + 1);
        while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
        while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
        if (t.starts_with("W/")) t.remove_prefix(2);
        if (t == "*" || t == etag) return true;
    }
    return false;
}

ApiError methodNotAllowed(const std::string& allow) {
    ApiError e(405, "method_not_allowed", "allowed: " + allow);
    e.allow = allow;  // errorResponse sends it as the Allow header HTTP asks for
    return e;
}

std::string mimeFor(const fs::path& p) {
    const std::string e = p.extension().string();
    if (e == ".html" || e == ".htm") return "text/html; charset=utf-8";
    if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
    if (e == ".css") return "text/css; charset=utf-8";
    if (e == ".json" || e == ".map") return "application/json";
    if (e == ".svg") return "image/svg+xml";
    if (e == ".png") return "image/png";
    if (e == ".jpg" || e == ".jpeg") return "image/jpeg";
    if (e == ".ico") return "image/x-icon";
    if (e == ".wasm") return "application/wasm";
    if (e == ".txt") return "text/plain; charset=utf-8";
    return "application/octet-stream";
}

const nlohmann::json* bodyMember(const nlohmann::json& j, const char* key, const char* path) {
    auto it = j.find(key);
    if (it == j.end()) return nullptr;
    if (!it->is_object()) throw ApiError(400, "invalid_field", "must be an object", path);
    return &*it;
}

/// The body's "fps" and "refine_ms" (protocol::parseStreamSettings), as 400 invalid_field.
protocol::StreamSettingsPatch bodyStreamSettings(const nlohmann::json& j) {
    try {
        return protocol::parseStreamSettings(j);
    } catch (const core::ValidationError& e) {
        throw fromValidation(e);
    }
}

bool isStateChanging(const std::string& method) {
    return method != "GET" && method != "HEAD" && method != "OPTIONS";
}

ApiError unknownSession(const std::string& id) {
    return ApiError(404, "unknown_session", "no session '" + id.substr(0, 64) + "'");
}

/// True when `file` is `root` or lies under it, compared by whole path components, so that a
/// sibling folder whose name starts with the root's ("web" and "web-evil") is outside.
bool isUnder(const fs::path& file, const fs::path& root) {
    auto f = file.begin();
    for (auto r = root.begin(); r != root.end(); ++r, ++f) {
        if (r->empty() && std::next(r) == root.end()) break;  // a trailing separator
        if (f == file.end() || *f != *r) return false;
    }
    return true;
}

nlohmann::json parseBodyObject(const std::string& body) {
    if (body.empty()) return nlohmann::json::object();
    nlohmann::json j = protocol::parseJson(body);
    if (!j.is_object()) throw ApiError(400, "bad_request", "body must be a JSON object");
    return j;
}

}  // namespace

Response jsonResponse(const nlohmann::json& j, int status) {
    Response r;
    r.status = status;
    r.body = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return r;
}

Api::Api(const ServerConfig& config, RenderService& service, EncodePool& pool, Metrics& metrics)
    : mConfig(config),
      mAccess(config),
      mService(service),
      mPool(pool),
      mMetrics(metrics),
      mCache(static_cast<std::size_t>(config.cacheFrames), config.cacheBytes) {}

void Api::handle(Request req, Responder done) {
    ++mMetrics.httpRequests;
    // Count errors on the way out, whichever thread answers.
    // CORS headers go on every answer to an allowed other origin, errors included, so its page
    // can read why a request failed.
    Responder counted = [this, done = std::move(done),
                         cors = mAccess.corsHeaders(req)](Response r) {
        if (r.status >= 400) ++mMetrics.httpErrors;
        for (const auto& h : cors) r.headers.push_back(h);
        done(std::move(r));
    };
    try {
        mAccess.checkHost(req);
        if (req.method == "OPTIONS") return counted(mAccess.preflight(req));
        // Before authentication: a cross-site page must not even learn whether it has a token.
        if (isStateChanging(req.method)) mAccess.checkOrigin(req);
        if (!mAccess.isPublic(req)) req.owner = mAccess.authenticate(req, false);
        route(req, counted);
    } catch (...) {
        counted(errorResponse(toApiError(std::current_exception())));
    }
}

void Api::route(Request& req, const Responder& done) {
    const std::string& p = req.path;
    const bool get = req.method == "GET" || req.method == "HEAD";
    if (p == "/metrics") {
        if (!get) throw methodNotAllowed("GET");
        Response r;
        r.contentType = "text/plain; version=0.0.4";
        r.body = mMetrics.prometheus(mService.sessionCount());
        return done(std::move(r));
    }
    if (!p.starts_with("/api/")) {
        if (!get) throw methodNotAllowed("GET");
        return done(staticFile(req));
    }
    constexpr std::string_view kBase = "/api/v1";
    if (!p.starts_with(kBase)) throw ApiError(404, "not_found", "no such endpoint");
    const std::string rest = p.substr(kBase.size());
    if (rest == "/render") {
        if (req.method != "POST") throw methodNotAllowed("POST");
        return render(req, done);
    }
    if (rest == "/sessions" || rest.starts_with("/sessions/")) return sessions(req, rest, done);
    if (rest == "/health" || rest == "/info" || rest == "/stages" || rest == "/scenes" ||
        rest == "/openapi.yaml" || rest == "/schema") {
        if (!get) throw methodNotAllowed("GET");
    }
    if (rest == "/health") {
        // Draining turns health to 503 first, so a load balancer stops sending work here.
        const bool draining = mService.draining();
        const bool ok = mService.running() && !draining;
        return done(jsonResponse({{"status", ok         ? "ok"
                                             : draining ? "draining"
                                                        : "down"}},
                                 ok ? 200 : 503));
    }
    if (rest == "/info") return done(info());
    if (rest == "/openapi.yaml") {
        // protocol/openapi.yaml, embedded at build time: the spec of this very binary.
        Response r;
        r.contentType = "application/yaml";
        r.body = std::string(embedded::shaderSource("openapi.yaml"));
        return done(std::move(r));
    }
    // The knobs and ranges from their one definition (core/Knobs.h): clients keep no copy.
    if (rest == "/schema") return done(jsonResponse(protocol::schemaJson()));
    if (rest == "/stages") {
        nlohmann::json arr = nlohmann::json::array();
        for (std::size_t i = 0; i < core::kStageCount; ++i)
            arr.push_back({{"index", i},
                           {"name", core::kStageNames[i]},
                           {"description", core::kStageDescriptions[i]}});
        return done(jsonResponse({{"stages", arr}}));
    }
    if (rest == "/scenes") {
        const auto& i = mService.info();
        nlohmann::json details = nlohmann::json::array();
        std::vector<std::string> names = i.scenes;
        if (i.sceneList) names.clear();
        if (i.sceneList)
            for (const auto& e : i.sceneList()) {
                names.push_back(e.name);
                nlohmann::json d = {{"name", e.name}, {"state", e.state}};
                if (e.state == "ready")
                    d.update({{"triangles", e.triangles},
                              {"bounds", {{"min", e.boundsMin}, {"max", e.boundsMax}}},
                              {"bytes", e.bytes}});
                if (!e.error.empty()) d["error"] = e.error;
                details.push_back(d);
            }
        // "default" is always served, whether or not the renderer's list names it.
        if (std::find(names.begin(), names.end(), "default") == names.end())
            names.insert(names.begin(), "default");
        return done(jsonResponse({{"scenes", names},
                                  {"skies", i.skies},
                                  {"loaded", mConfig.scene},
                                  {"details", details}}));
    }
    if (rest == "/stream")
        throw ApiError(426, "upgrade_required", "/api/v1/stream is a WebSocket endpoint");
    throw ApiError(404, "not_found", "no such endpoint");
}

Response Api::info() const {
    const auto& i = mService.info();
    nlohmann::json j = {
        {"name", "bodhi"},
        {"version", kVersion},
        {"protocol_version", protocol::kStreamVersion},
        {"gl_renderer", i.glRenderer},
        {"gl_vendor", i.glVendor},
        {"gl_version", i.glVersion},
        {"device", i.device},
        {"raster_auto", i.rasterAuto},
        {"gpu", mConfig.gpu},
        {"scene", mConfig.scene},
        {"http_port", mHttpPort},
        {"ws_port", mWsPort},
        {"ws_path", "/api/v1/stream"},
        {"limits",
         {{"max_image_side", std::min(mConfig.maxSize, i.maxImageSide)},
          {"max_sessions", mConfig.maxSessions},
          {"max_body_bytes", mConfig.maxBodyBytes},
          {"max_point_lights", core::kMaxPointLights},
          {"max_stream_fps", protocol::kMaxStreamFps},
          {"max_render_queue", mConfig.maxRenderQueue},
          {"max_render_ms", mConfig.maxRenderMs},
          {"max_connections", mConfig.maxConnections},
          {"max_connections_per_client", mConfig.maxConnectionsPerClient},
          {"header_timeout_s", mConfig.headerTimeoutS},
          {"idle_timeout_s", mConfig.idleTimeoutS},
          {"max_input_rate", mConfig.maxInputRate},
          {"max_sessions_per_token", mConfig.maxSessionsPerToken},
          {"max_bytes_in_flight", mConfig.maxBytesInFlight},
          {"drain_seconds", mConfig.drainSeconds}}},
        {"auth",
         {{"required", mAccess.authRequired()},
          {"scheme", mAccess.authRequired() ? "bearer" : "none"},
          {"ws_subprotocol", std::string(kWsSubprotocol)},
          {"ws_bearer_prefix", std::string(kWsBearerPrefix)}}},
    };
    nlohmann::json sceneLimits = nlohmann::json::object();
    for (const auto& f : core::kSceneLimitFields)
        sceneLimits[std::string(f.key)] = i.sceneLimits.*f.member;
    j["scene_limits"] = sceneLimits;
    const auto& table = mService.autoQuality();
    nlohmann::json scenes = nlohmann::json::array();
    nlohmann::json sizes = nlohmann::json::object();  // per scene, the sizes it was measured at
    for (const auto& e : table.entries()) {
        if (table.find(e.scene) == &e) scenes.push_back(e.scene);
        nlohmann::json& list = sizes[e.scene];
        if (list.is_null()) list = nlohmann::json::array();
        const std::string size = core::measuredSize(e);
        if (std::find(list.begin(), list.end(), size) == list.end()) list.push_back(size);
    }
    // Which encoder makes the frames: the GPU one for JPEG finals when the renderer has it.
    nlohmann::json counts = nlohmann::json::object();
    for (std::size_t e = 0; e < core::kEncoderNames.size(); ++e)
        counts[std::string(core::kEncoderNames[e])] =
            mMetrics.encoded(static_cast<core::Encoder>(e));
    j["encoder"] = {{"jpeg", mService.gpuJpeg() ? "gpu_jpeg" : "turbojpeg"},
                    {"gpu_jpeg_available", i.gpuJpeg},
                    {"gpu_jpeg_note", i.gpuJpegNote},
                    {"last_frame", core::encoderName(mMetrics.lastEncoder())},
                    {"stages_encoded", counts},
                    {"cpu_threads", mPool.threads()}};
    // The H.264 encoder a new video session gets here (found once, by opening an NVENC session).
    const auto& video = codec::video::encoderChoice();
    j["encoder"]["video"] = {{"h264", video.name.empty() ? nlohmann::json() : nlohmann::json(video.name)},
                             {"hardware", video.hardware},
                             {"note", video.note},
                             {"allowed_hardware", mConfig.video.allowHardware},
                             {"preset", mConfig.video.preset},
                             {"threads", mConfig.video.threads},
                             {"crf", mConfig.video.crf}};
    j["auto_quality"] = {{"loaded", table.loaded()},
                         {"source", table.source()},
                         {"scenes", scenes},
                         {"sizes", sizes},
                         {"error", table.loaded() ? std::string() : table.error()}};
    return jsonResponse(j);
}

void Api::render(const Request& req, const Responder& done) {
    FrameDesc desc = req.body.empty() ? FrameDesc{} : protocol::parseFrameDesc(req.body);
    if (desc.stages.size() != 1)
        throw ApiError(400, "invalid_field",
                       "POST /render returns one image: name one stage (a session streams several)",
                       "stages");
    if (core::isVideo(desc.format))
        throw ApiError(400, "invalid_field",
                       "h264 is a stream format: a session streams it (POST /render returns one "
                       "image: jpeg, png or exr)",
                       "format");
    // quality=auto is applied here, before hashing: the ETag and cache key follow the knobs
    // the table chose.
    desc = mService.admit(desc);
    const std::uint64_t key = protocol::frameDescHash(desc);
    const std::string etag = "\"" + protocol::frameDescHashHex(desc) + "\"";

    if (etagMatches(req.header("if-none-match"), etag)) {
        ++mMetrics.notModified;
        Response r;
        r.status = 304;
        r.contentType.clear();
        r.headers = {{"ETag", etag}};
        return done(std::move(r));
    }
    if (auto hit = mCache.find(key)) {
        ++mMetrics.cacheHits;
        mMetrics.bytesSent += hit->body.size();
        Response r;
        r.contentType = hit->contentType;
        r.body = hit->body;
        r.headers = hit->headers;
        r.headers.emplace_back("ETag", etag);
        r.headers.emplace_back("X-Bodhi-Cache", "hit");
        return done(std::move(r));
    }
    const core::ImageFormat format = desc.format;
    FrameMeta meta;
    meta.setRequest(desc, mService.autoQuality());
    meta.predictedMs = mService.predictCost(desc).totalMs();
    // `done` is copied, not moved: if renderOnce throws, handle() still answers through it.
    // The render thread renders; an encode thread encodes (FrameEncoder) and answers here.
    mService.renderOnce(std::move(desc), req.clientGone, [=, this](RenderResult result) {
        try {
            if (result.error) std::rethrow_exception(result.error);
            FrameMeta m = meta;
            m.setFrame(*result.image);
            m.encodeMs = result.encoded.encodeMs;
            m.encoder = result.encoded.encoder;
            auto cached = std::make_shared<CachedFrame>();
            cached->contentType = std::string(protocol::formatMime(format));
            cached->body = std::move(result.bytes);
            cached->headers = restHeaders(m);
            mCache.put(key, cached);
            Response r;
            r.contentType = cached->contentType;
            r.body = cached->body;
            r.headers = cached->headers;
            r.headers.emplace_back("ETag", etag);
            r.headers.emplace_back("X-Bodhi-Cache", "miss");
            mMetrics.bytesSent += r.body.size();
            done(std::move(r));
        } catch (...) {
            done(errorResponse(toApiError(std::current_exception())));
        }
    });
}

void Api::sessions(const Request& req, const std::string& rest, const Responder& done) {
    if (rest == "/sessions") {
        if (req.method == "GET") {
            // Only the caller's own: other tokens' session ids are capabilities to them.
            nlohmann::json arr = nlohmann::json::array();
            for (const auto& s : mService.sessions())
                if (s.ownerId == req.owner) arr.push_back(toJson(s));
            return done(jsonResponse({{"sessions", arr}}));
        }
        if (req.method != "POST") throw methodNotAllowed("GET, POST");
        const nlohmann::json body = parseBodyObject(req.body);
        for (const auto& [k, v] : body.items())
            if (k != "desc" && !protocol::isStreamSettingKey(k))
                throw ApiError(400, "invalid_field", "unknown field", k);
        protocol::StreamSettings stream;
        bodyStreamSettings(body).applyTo(stream);
        const auto s =
            mService.createSession(bodyMember(body, "desc", "desc"), stream, nullptr, req.owner);
        Response r = jsonResponse(toJson(s), 201);
        r.headers.emplace_back("Location", "/api/v1/sessions/" + s.id);
        return done(std::move(r));
    }
    const std::string id = rest.substr(std::string_view("/sessions/").size());
    if (id.empty() || id.find('/') != std::string::npos)
        throw ApiError(404, "not_found", "no such endpoint");
    // Another owner's session answers exactly like a missing one (404, not 403): its id must not
    // be confirmed to someone who guessed it. Owners never change, so checking first is enough.
    auto s = mService.session(id);
    if (!s || s->ownerId != req.owner) throw unknownSession(id);
    if (req.method == "GET") return done(jsonResponse(toJson(*s)));
    if (req.method == "DELETE") {
        if (!mService.deleteSession(id)) throw unknownSession(id);
        Response r;
        r.status = 204;
        r.contentType.clear();
        return done(std::move(r));
    }
    if (req.method == "PATCH") {
        const nlohmann::json body = parseBodyObject(req.body);
        std::optional<std::uint64_t> seq;
        for (const auto& [k, v] : body.items()) {
            if (k == "seq") {
                if (!v.is_number_unsigned())
                    throw ApiError(400, "invalid_field", "must be an unsigned integer", "seq");
                seq = v.get<std::uint64_t>();
            } else if (k != "desc" && !protocol::isStreamSettingKey(k)) {
                throw ApiError(400, "invalid_field", "unknown field", k);
            }
        }
        const auto stream = bodyStreamSettings(body);
        const nlohmann::json* patch = bodyMember(body, "desc", "desc");
        try {
            return done(jsonResponse(toJson(mService.updateSession(id, patch, stream, seq))));
        } catch (const core::ValidationError& e) {
            // Paths inside the body are under "desc".
            ApiError a = fromValidation(e);
            a.field = a.field.empty() ? "desc" : "desc." + a.field;
            throw a;
        }
    }
    throw methodNotAllowed("GET, PATCH, DELETE");
}

Response Api::staticFile(const Request& req) const {
    std::error_code ec;
    const fs::path root = fs::weakly_canonical(mConfig.webRoot, ec);
    if (ec || !fs::is_directory(root, ec)) {
        if (req.path == "/" || req.path == "/index.html") {
            Response r;
            r.contentType = "text/html; charset=utf-8";
            r.body =
                "<!doctype html><title>Bodhi</title><h1>Bodhi render server</h1>"
                "<p>The web client is not built (no " +
                mConfig.webRoot + "). The API is at <a href=\"/api/v1/info\">/api/v1/info</a>.</p>";
            return r;
        }
        throw ApiError(404, "not_found", "no such file");
    }
    std::string rel = req.path;
    // Origin-form targets only ("/..."): "../x" or "x" is no path of ours.
    if (!rel.starts_with('/')) throw ApiError(404, "not_found", "no such file");
    if (rel.back() == '/') rel += "index.html";
    // Refuse anything that could step outside the root before touching the file system...
    if (rel.find('\0') != std::string::npos || rel.find('\\') != std::string::npos)
        throw ApiError(404, "not_found", "no such file");
    for (const auto& part : fs::path(rel))
        if (part == "..") throw ApiError(404, "not_found", "no such file");
    // ...and check where it resolved to (symbolic links included), by whole path components.
    const fs::path file = fs::canonical(root / fs::path(rel).relative_path(), ec);
    if (ec || !isUnder(file, root) || !fs::is_regular_file(file, ec))
        throw ApiError(404, "not_found", "no such file");
    std::ifstream in(file, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    Response r;
    r.contentType = mimeFor(file);
    r.body = ss.str();
    return r;
}

}  // namespace bodhi::server
