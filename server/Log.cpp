#include "server/Log.h"

#include <atomic>
#include <memory>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace bodhi::server::log {

namespace {

std::atomic<Format> gFormat{Format::Text};

spdlog::level::level_enum toSpd(Level l) {
    switch (l) {
        case Level::Debug:
            return spdlog::level::debug;
        case Level::Info:
            return spdlog::level::info;
        case Level::Warn:
            return spdlog::level::warn;
        case Level::Error:
            return spdlog::level::err;
        case Level::Off:
            return spdlog::level::off;
    }
    return spdlog::level::info;
}

/// stdout, so a service manager (journald, kubectl logs) gets the log with the start-up lines.
spdlog::logger& logger() {
    static const std::shared_ptr<spdlog::logger> l = [] {
        auto sink = std::make_shared<spdlog::sinks::stdout_sink_mt>();
        auto made = std::make_shared<spdlog::logger>("bodhi", sink);
        made->set_level(spdlog::level::warn);
        made->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %l %v", spdlog::pattern_time_type::utc);
        made->flush_on(spdlog::level::trace);  // a line per request: unbuffered, like the banner
        return made;
    }();
    return *l;
}

const nlohmann::json::error_handler_t kReplace = nlohmann::json::error_handler_t::replace;

}  // namespace

std::string formatLine(std::string_view event, const nlohmann::json& fields);

bool parseLevel(std::string_view s, Level& out) {
    constexpr std::pair<std::string_view, Level> kNames[] = {{"debug", Level::Debug},
                                                             {"info", Level::Info},
                                                             {"warn", Level::Warn},
                                                             {"error", Level::Error},
                                                             {"off", Level::Off}};
    for (const auto& [name, level] : kNames)
        if (s == name) {
            out = level;
            return true;
        }
    return false;
}

bool parseFormat(std::string_view s, Format& out) {
    if (s != "text" && s != "json") return false;
    out = s == "json" ? Format::Json : Format::Text;
    return true;
}

void configure(Level level, Format format) {
    gFormat = format;
    auto& l = logger();
    l.set_level(toSpd(level));
    if (format == Format::Json)
        l.set_pattern(R"({"ts":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l",%v})",
                      spdlog::pattern_time_type::utc);
    else
        l.set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %l %v", spdlog::pattern_time_type::utc);
}

bool enabled(Level level) {
    return logger().should_log(toSpd(level));
}

void write(Level level, std::string_view event, const nlohmann::json& fields) {
    if (!enabled(level)) return;
    logger().log(toSpd(level), "{}", formatLine(event, fields));
}

void notice(std::string_view event, const nlohmann::json& fields) {
    // Bypasses the level, not the sink: spdlog's sink mutex still keeps lines whole.
    auto& l = logger();
    l.sinks().front()->log(
        spdlog::details::log_msg(l.name(), spdlog::level::info, formatLine(event, fields)));
    l.sinks().front()->flush();
}

std::string formatLine(std::string_view event, const nlohmann::json& fields) {
    std::string line;
    if (gFormat == Format::Json) {
        // The pattern opens and closes the object around this: "event":..., then the fields.
        line = "\"event\":" + nlohmann::json(event).dump();
        for (const auto& [k, v] : fields.items())
            line += "," + nlohmann::json(k).dump() + ":" + v.dump(-1, ' ', false, kReplace);
    } else {
        line = std::string(event);
        for (const auto& [k, v] : fields.items()) {
            line += ' ';
            line += k;
            line += '=';
            // Strings without spaces or quotes bare, others quoted JSON-style, so a line splits
            // on spaces unambiguously.
            if (v.is_string()) {
                const auto& s = v.get_ref<const std::string&>();
                bool bare = !s.empty();
                for (unsigned char c : s)
                    if (c <= ' ' || c >= 0x7f || c == '"' || c == '=' || c == '\\') bare = false;
                line += bare ? s : v.dump(-1, ' ', false, kReplace);
            } else {
                line += v.dump(-1, ' ', false, kReplace);
            }
        }
    }
    return line;
}

}  // namespace bodhi::server::log
