#pragma once
// The server's log: spdlog underneath (levels, one thread-safe sink, UTC timestamps), one line per
// event. Text lines read "event key=value ..."; --log-format json writes one JSON object per line
// ({"ts","level","event",...fields}) for a log shipper. Field values are never secrets: callers
// pass no tokens and no Authorization header (HttpConnection.cpp's access log records neither).
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace bodhi::server::log {

enum class Level { Debug, Info, Warn, Error, Off };
enum class Format { Text, Json };

/// "debug|info|warn|error|off" -> Level; false for anything else.
bool parseLevel(std::string_view s, Level& out);
bool parseFormat(std::string_view s, Format& out);

/// Until configured (runServer does) only warnings and errors are written, so servers that
/// tests and fuzzers start in-process stay quiet.
void configure(Level level, Format format);
bool enabled(Level level);

/// One event: `fields` is a JSON object of scalars.
void write(Level level, std::string_view event, const nlohmann::json& fields);
/// Start-up and shutdown notices: written whatever the level (a service that says nothing about
/// where it listens is no use), as a "notice" line in the configured format.
void notice(std::string_view event, const nlohmann::json& fields);
inline void info(std::string_view event, const nlohmann::json& fields) {
    write(Level::Info, event, fields);
}
inline void warn(std::string_view event, const nlohmann::json& fields) {
    write(Level::Warn, event, fields);
}

}  // namespace bodhi::server::log
