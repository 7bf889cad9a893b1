// WebSocket client messages as WsConnection applies them (protocol::parseClientMessage, then
// RenderService::updateSession on a live session): only ValidationError / ApiError may come out,
// and a rejected message leaves the session's desc as it was (all or nothing).
#include <cstdlib>
#include <string_view>

#include "fuzz/FuzzServer.h"
#include "protocol/Json.h"
#include "protocol/Stream.h"
#include "server/Http.h"

using namespace bodhi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    auto& fs = fuzz::fuzzServer();
    // Small, so that the server's limits (FuzzServer: 64 px) accept it.
    static const nlohmann::json small = {{"width", 32}, {"height", 32}};
    static const std::string id = fs.service->createSession(&small, {}).id;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const auto before = fs.service->session(id);
    if (!before) std::abort();
    try {
        const protocol::ClientMessage m = protocol::parseClientMessage(text);
        std::optional<std::uint64_t> seq;
        if (m.hasSeq) seq = m.seq;
        using T = protocol::ClientMessageType;
        if (m.type == T::Stream)
            fs.service->updateSession(id, nullptr, m.stream, seq);
        else if (m.type != T::Stats)
            fs.service->updateSession(id, &m.patch, {}, seq);
        return 0;
    } catch (const core::ValidationError&) {
    } catch (const server::ApiError&) {
    }
    const auto after = fs.service->session(id);
    if (!after || protocol::frameDescHash(after->desc) != protocol::frameDescHash(before->desc))
        std::abort();
    return 0;
}
