// REST request handling (server/Api.cpp, Access.cpp, Http.cpp) with a fake renderer. Input:
//   METHOD TARGET\n(name: value\n)*\nbody
// Every request must be answered exactly once, within a few seconds, with a status in [200, 600)
// and, for errors, the one JSON error shape.
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <future>
#include <string>
#include <string_view>

#include "fuzz/FuzzServer.h"
#include "server/Http.h"

using namespace bodhi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    auto& fs = fuzz::fuzzServer();
    std::string_view in(reinterpret_cast<const char*>(data), size);
    auto line = [&]() {
        const auto nl = in.find('\n');
        std::string_view l = in.substr(0, nl);
        in = nl == std::string_view::npos ? std::string_view{} : in.substr(nl + 1);
        return l;
    };
    server::Request r;
    std::string_view first = line();
    const auto sp = first.find(' ');
    r.method = std::string(first.substr(0, sp));
    const std::string_view target = sp == std::string_view::npos ? "" : first.substr(sp + 1);
    const auto q = target.find('?');
    r.path = server::percentDecode(target.substr(0, q));
    if (q != std::string_view::npos) r.query = server::parseQuery(target.substr(q + 1));
    for (std::string_view h = line(); !h.empty(); h = line()) {
        const auto colon = h.find(':');
        std::string name(h.substr(0, colon));
        for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        std::string_view value = colon == std::string_view::npos ? "" : h.substr(colon + 1);
        while (!value.empty() && value.front() == ' ') value.remove_prefix(1);
        r.headers.emplace_back(std::move(name), std::string(value));
    }
    r.body = std::string(in);

    auto answered = std::make_shared<std::promise<server::Response>>();
    auto count = std::make_shared<std::atomic<int>>(0);
    fs.api->handle(std::move(r), [answered, count](server::Response res) {
        if (count->fetch_add(1) == 0)
            answered->set_value(std::move(res));
        else
            std::abort();  // answered twice
    });
    auto f = answered->get_future();
    if (f.wait_for(std::chrono::seconds(5)) != std::future_status::ready) std::abort();  // hang
    const server::Response res = f.get();
    if (res.status < 200 || res.status >= 600) std::abort();
    if (res.status >= 400) {
        const auto j = nlohmann::json::parse(res.body, nullptr, false);
        if (!j.is_object() || !j.contains("error") || !j["error"]["code"].is_string()) std::abort();
    }
    fs.reset();
    return 0;
}
