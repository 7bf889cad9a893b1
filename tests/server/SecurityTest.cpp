// "Safe to expose": tokens and session ownership, Origin/Host checks and CORS, static
// file containment, connection/input/cost limits, faults and graceful drain. Each test is what a
// hostile client would try, against the in-process server with FakeRenderer.
#include <gtest/gtest.h>

#include <httplib.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <thread>

#include "app/ServeCommand.h"
#include "server/Access.h"
#include "server/ServerConfig.h"
#include "tests/server/TestServer.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using namespace bodhi::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kTokenA = "alpha-token-0123456789";
const std::string kTokenB = "bravo-token-0123456789";

server::ServerConfig authConfig() {
    auto c = testConfig();
    c.tokens = {kTokenA, kTokenB};
    return c;
}

httplib::Headers bearer(const std::string& t) {
    return {{"Authorization", "Bearer " + t}};
}

/// Sends raw bytes on a new connection and returns everything read until the server closes or
/// `timeout` passes: for requests httplib will not send (no leading '/', huge headers).
std::string rawHttp(int port, const std::string& bytes, std::chrono::milliseconds timeout = 3s) {
    net::io_context ioc;
    tcp::socket sock(ioc);
    sock.connect({net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
    net::write(sock, net::buffer(bytes));
    std::string out;
    std::array<char, 4096> buf{};
    const auto end = std::chrono::steady_clock::now() + timeout;
    timeval tv{0, 100000};
    ::setsockopt(sock.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    while (std::chrono::steady_clock::now() < end) {
        beast::error_code ec;
        const std::size_t n = sock.read_some(net::buffer(buf), ec);
        out.append(buf.data(), n);
        if (ec && ec != net::error::would_block && ec != net::error::try_again) break;
        if (out.find("\r\n\r\n") != std::string::npos) {
            // Stop once the body named by Content-Length is in.
            const auto cl = out.find("Content-Length: ");
            const auto head = out.find("\r\n\r\n") + 4;
            if (cl != std::string::npos && out.size() >= head + std::stoul(out.substr(cl + 16)))
                break;
        }
    }
    return out;
}

int statusOf(const std::string& raw) {
    return raw.size() > 12 ? std::atoi(raw.substr(9, 3).c_str()) : 0;
}

std::string errorCode(const httplib::Result& r) {
    if (!r) return "(no response)";
    auto j = json::parse(r->body, nullptr, false);
    return j.is_object() && j.contains("error") ? j["error"]["code"].get<std::string>() : r->body;
}

}  // namespace

// --- 1. tokens and ownership ------------------------------------------------------------------

TEST(Auth, RestNeedsAValidBearerTokenAndHealthStaysPublic) {
    TestServer srv(authConfig());
    httplib::Client cli("127.0.0.1", srv.port());
    const std::string body = R"({"width": 32, "height": 32})";
    auto none = cli.Post("/api/v1/render", body, "application/json");
    ASSERT_TRUE(none);
    EXPECT_EQ(none->status, 401);
    EXPECT_EQ(errorCode(none), "unauthorized");
    EXPECT_NE(none->get_header_value("WWW-Authenticate").find("Bearer"), std::string::npos);
    auto wrong =
        cli.Post("/api/v1/render", bearer("alpha-token-0123456788"), body, "application/json");
    EXPECT_EQ(wrong->status, 401);
    EXPECT_EQ(wrong->body, none->body) << "a wrong token and no token look the same";
    EXPECT_EQ(cli.Post("/api/v1/render", bearer(kTokenB), body, "application/json")->status, 200);
    EXPECT_EQ(srv.probe->renders, 1) << "only the authenticated request rendered";

    EXPECT_EQ(cli.Get("/api/v1/info")->status, 401);
    EXPECT_EQ(cli.Get("/api/v1/sessions")->status, 401);
    EXPECT_EQ(cli.Get("/metrics")->status, 401) << "metrics are private by default";
    EXPECT_EQ(cli.Get("/metrics", bearer(kTokenA))->status, 200);
    EXPECT_EQ(cli.Get("/api/v1/health")->status, 200) << "health is public by default";
    EXPECT_EQ(cli.Get("/")->status, 200) << "the page that asks for the token loads";
}

TEST(Auth, HealthAndMetricsVisibilityAreSeparateFlags) {
    auto c = authConfig();
    c.publicHealth = false;
    c.publicMetrics = true;
    TestServer srv(c);
    httplib::Client cli("127.0.0.1", srv.port());
    EXPECT_EQ(cli.Get("/api/v1/health")->status, 401);
    EXPECT_EQ(cli.Get("/api/v1/health", bearer(kTokenA))->status, 200);
    EXPECT_EQ(cli.Get("/metrics")->status, 200);
}

TEST(Auth, SessionsAreInvisibleAndImmutableToOtherTokens) {
    TestServer srv(authConfig());
    httplib::Client cli("127.0.0.1", srv.port());
    auto created = cli.Post("/api/v1/sessions", bearer(kTokenA), "", "application/json");
    ASSERT_EQ(created->status, 201);
    const std::string id = json::parse(created->body)["id"];
    const std::string path = "/api/v1/sessions/" + id;

    // Token B: exactly what a session that does not exist gets.
    auto missing = cli.Get("/api/v1/sessions/0123456789abcdef", bearer(kTokenB));
    auto other = cli.Get(path, bearer(kTokenB));
    EXPECT_EQ(other->status, 404);
    EXPECT_EQ(errorCode(other), "unknown_session");
    EXPECT_EQ(cli.Patch(path, bearer(kTokenB), R"({"fps": 5})", "application/json")->status, 404);
    EXPECT_EQ(cli.Delete(path, bearer(kTokenB))->status, 404);
    EXPECT_EQ(json::parse(cli.Get("/api/v1/sessions", bearer(kTokenB))->body)["sessions"].size(),
              0u);
    EXPECT_EQ(missing->status, other->status);
    WsClient join;
    join.headers = {{"Authorization", "Bearer " + kTokenB}};
    EXPECT_NE(join.connect(srv.port(), "/api/v1/stream?session=" + id), 101);
    EXPECT_EQ(rawUpgrade(srv.port(), "/api/v1/stream?session=" + id,
                         {{"Authorization", "Bearer " + kTokenB}})
                  .first,
              404);

    // Token A still owns it, unchanged.
    auto mine = cli.Get(path, bearer(kTokenA));
    ASSERT_EQ(mine->status, 200);
    EXPECT_EQ(json::parse(mine->body)["fps"], 0.0);
    EXPECT_FALSE(json::parse(mine->body).contains("owner")) << "the owner is not published";
    EXPECT_EQ(json::parse(cli.Get("/api/v1/sessions", bearer(kTokenA))->body)["sessions"].size(),
              1u);
    EXPECT_EQ(cli.Delete(path, bearer(kTokenA))->status, 204);
}

TEST(Auth, WebSocketTakesTheTokenAsASubprotocolAndNeverEchoesIt) {
    TestServer srv(authConfig());
    EXPECT_EQ(rawUpgrade(srv.port(), "/api/v1/stream").first, 401);
    EXPECT_EQ(rawUpgrade(srv.port(), "/api/v1/stream",
                         {{"Sec-WebSocket-Protocol", "bodhi, bodhi.bearer.not-a-valid-token-xx"}})
                  .first,
              401);
    EXPECT_EQ(srv.server->stats().sessions, 0u);

    WsClient ws;
    ws.headers = {{"Sec-WebSocket-Protocol", "bodhi, bodhi.bearer." + kTokenA}};
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    EXPECT_EQ(ws.subprotocol(), "bodhi");
    auto hello = ws.text("hello");
    ASSERT_TRUE(hello);
    ws.send(R"({"type": "resize", "width": 32, "height": 32})");
    EXPECT_TRUE(ws.frame());

    // The socket's session belongs to token A: B cannot see it, A can.
    httplib::Client cli("127.0.0.1", srv.port());
    const std::string id = (*hello)["session"];
    EXPECT_EQ(cli.Get("/api/v1/sessions/" + id, bearer(kTokenB))->status, 404);
    EXPECT_EQ(cli.Get("/api/v1/sessions/" + id, bearer(kTokenA))->status, 200);

    WsClient header;  // non-browser clients may use the Authorization header instead
    header.headers = {{"Authorization", "Bearer " + kTokenB}};
    EXPECT_EQ(header.connect(srv.port(), "/api/v1/stream"), 101);
}

TEST(Auth, SessionsPerTokenAreLimited) {
    auto c = authConfig();
    c.maxSessionsPerToken = 2;
    TestServer srv(c);
    httplib::Client cli("127.0.0.1", srv.port());
    for (int i = 0; i < 2; ++i)
        ASSERT_EQ(cli.Post("/api/v1/sessions", bearer(kTokenA), "", "application/json")->status,
                  201);
    auto third = cli.Post("/api/v1/sessions", bearer(kTokenA), "", "application/json");
    EXPECT_EQ(third->status, 429);
    EXPECT_EQ(errorCode(third), "too_many_sessions");
    EXPECT_EQ(
        rawUpgrade(srv.port(), "/api/v1/stream", {{"Authorization", "Bearer " + kTokenA}}).first,
        429);
    EXPECT_EQ(cli.Post("/api/v1/sessions", bearer(kTokenB), "", "application/json")->status, 201)
        << "another token is not affected";
}

TEST(Auth, WithoutTokensTheServerRefusesANonLoopbackAddress) {
    auto c = testConfig();
    c.host = "0.0.0.0";
    server::Server open(c, [](const server::ServerConfig&) {
        return std::make_unique<FakeRenderer>(FakeRenderer::Options{});
    });
    try {
        open.start();
        ADD_FAILURE() << "started on 0.0.0.0 without tokens";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("--insecure-no-auth"), std::string::npos);
    }
    c.insecureNoAuth = true;
    TestServer allowed(c);
    EXPECT_GT(allowed.port(), 0);
    auto t = authConfig();
    t.host = "0.0.0.0";
    TestServer withTokens(t);
    EXPECT_GT(withTokens.port(), 0);
}

TEST(Auth, TokenFilesSkipCommentsRejectWeakTokensAndAreNeverPrinted) {
    const fs::path dir = fs::temp_directory_path() / ("bodhi-tok-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "ok") << "# ops team\n  " << kTokenA << "  \n\n" << kTokenB << "\r\n";
    std::ofstream(dir / "short") << "tiny\n";
    std::ofstream(dir / "spaces") << "a token with spaces in it\n";
    std::ofstream(dir / "empty") << "# nothing\n";
    EXPECT_EQ(server::loadTokens((dir / "ok").string()),
              (std::vector<std::string>{kTokenA, kTokenB}));
    for (const char* bad : {"short", "spaces", "empty", "missing"}) {
        try {
            server::loadTokens((dir / bad).string());
            ADD_FAILURE() << bad;
        } catch (const std::runtime_error& e) {
            EXPECT_EQ(std::string(e.what()).find("tiny"), std::string::npos) << e.what();
        }
    }
    ::setenv("BODHI_TOKEN_FILE", (dir / "ok").c_str(), 1);
    server::ServerConfig c;
    std::string error;
    bool help = false;
    const char* argv[] = {"serve"};
    ASSERT_TRUE(app::parseServeArgs(1, const_cast<char**>(argv), c, error, help)) << error;
    ::unsetenv("BODHI_TOKEN_FILE");
    EXPECT_EQ(c.tokens.size(), 2u);
    std::ostringstream printed;
    server::printConfig(printed, c);
    EXPECT_EQ(printed.str().find(kTokenA), std::string::npos) << printed.str();
    EXPECT_NE(printed.str().find("2 bearer token"), std::string::npos) << printed.str();
    fs::remove_all(dir);
}

TEST(Auth, TokenComparisonIsExact) {
    using server::constantTimeEquals;
    EXPECT_TRUE(constantTimeEquals(kTokenA, kTokenA));
    EXPECT_FALSE(constantTimeEquals(kTokenA + "x", kTokenA));
    EXPECT_FALSE(constantTimeEquals(kTokenA.substr(1), kTokenA));
    EXPECT_FALSE(constantTimeEquals("", kTokenA));
    EXPECT_FALSE(constantTimeEquals("", ""));
    // Same length, differing only in the last byte, or a repetition of a shorter token.
    std::string last = kTokenA;
    last.back() ^= 1;
    EXPECT_FALSE(constantTimeEquals(last, kTokenA));
    EXPECT_FALSE(constantTimeEquals("abcabc", "abc"));
}

// --- 2. Origin, CORS and Host -----------------------------------------------------------------

TEST(Origin, CrossSitePostsAndUpgradesAreRefusedBeforeTheyRender) {
    TestServer srv;
    httplib::Client cli("127.0.0.1", srv.port());
    const httplib::Headers evil = {{"Origin", "http://evil.example"}};
    // The "simple" request a page can send without a preflight.
    auto plain = cli.Post("/api/v1/render", evil, R"({"width": 32, "height": 32})", "text/plain");
    ASSERT_TRUE(plain);
    EXPECT_EQ(plain->status, 403);
    EXPECT_EQ(errorCode(plain), "forbidden_origin");
    EXPECT_TRUE(plain->get_header_value("Access-Control-Allow-Origin").empty());
    EXPECT_EQ(cli.Post("/api/v1/sessions", evil, "", "text/plain")->status, 403);
    EXPECT_EQ(cli.Delete("/api/v1/sessions/x", evil)->status, 403);
    EXPECT_EQ(cli.Post("/api/v1/render", {{"Origin", "null"}}, "{}", "text/plain")->status, 403);
    EXPECT_EQ(srv.probe->renders, 0);
    EXPECT_EQ(srv.server->stats().sessions, 0u);
    auto [status, body] =
        rawUpgrade(srv.port(), "/api/v1/stream", {{"Origin", "http://evil.example"}});
    EXPECT_EQ(status, 403);
    EXPECT_EQ(json::parse(body)["error"]["code"], "forbidden_origin");
    EXPECT_EQ(srv.server->stats().sessions, 0u);

    // The page's own origin (what the web client sends) is fine, as is no Origin (curl).
    const std::string self = "http://127.0.0.1:" + std::to_string(srv.port());
    auto same = cli.Post("/api/v1/render", {{"Origin", self}}, R"({"width": 32, "height": 32})",
                         "application/json");
    EXPECT_EQ(same->status, 200) << same->body;
    EXPECT_EQ(rawUpgrade(srv.port(), "/api/v1/stream",
                         {{"Origin", self}, {"Host", "127.0.0.1:" + std::to_string(srv.port())}})
                  .first,
              101);
}

TEST(Origin, AllowedOriginsGetCorsAnswersAndPreflightsOthersGetNothing) {
    auto c = testConfig();
    c.allowOrigins = {"https://app.example"};
    TestServer srv(c);
    httplib::Client cli("127.0.0.1", srv.port());
    const httplib::Headers pre = {
        {"Origin", "https://app.example"},
        {"Access-Control-Request-Method", "POST"},
        {"Access-Control-Request-Headers", "authorization, content-type"}};
    auto ok = cli.Options("/api/v1/render", pre);
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 204);
    EXPECT_EQ(ok->get_header_value("Access-Control-Allow-Origin"), "https://app.example");
    EXPECT_NE(ok->get_header_value("Access-Control-Allow-Methods").find("POST"), std::string::npos);
    EXPECT_NE(ok->get_header_value("Access-Control-Allow-Headers").find("Authorization"),
              std::string::npos);
    auto render = cli.Post("/api/v1/render", {{"Origin", "https://app.example"}},
                           R"({"width": 32, "height": 32})", "application/json");
    EXPECT_EQ(render->status, 200);
    EXPECT_EQ(render->get_header_value("Access-Control-Allow-Origin"), "https://app.example");
    EXPECT_NE(render->get_header_value("Access-Control-Expose-Headers").find("ETag"),
              std::string::npos);

    auto other = cli.Options("/api/v1/render", {{"Origin", "https://evil.example"},
                                                {"Access-Control-Request-Method", "POST"}});
    EXPECT_EQ(other->status, 403);
    EXPECT_TRUE(other->get_header_value("Access-Control-Allow-Origin").empty());
    auto get = cli.Get("/api/v1/info", {{"Origin", "https://evil.example"}});
    EXPECT_EQ(get->status, 200) << "a GET is answered, but without CORS the page cannot read it";
    EXPECT_TRUE(get->get_header_value("Access-Control-Allow-Origin").empty());
}

TEST(Origin, OnLoopbackOnlyLocalHostNamesAreAccepted) {
    auto c = testConfig();
    c.allowHosts = {"bodhi.internal"};
    TestServer srv(c);
    const std::string port = std::to_string(srv.port());
    auto get = [&](const std::string& host) {
        return statusOf(rawHttp(srv.port(), "GET /api/v1/info HTTP/1.1\r\nHost: " + host +
                                                "\r\nConnection: close\r\n\r\n"));
    };
    // A DNS-rebinding page reaches 127.0.0.1 under its own name.
    EXPECT_EQ(get("rebind.evil.example:" + port), 403);
    EXPECT_EQ(get("localhost:" + port), 200);
    EXPECT_EQ(get("127.0.0.1:" + port), 200);
    EXPECT_EQ(get("bodhi.internal"), 200);
    auto [status, body] =
        rawUpgrade(srv.port(), "/api/v1/stream", {{"Host", "rebind.evil.example"}});
    EXPECT_EQ(status, 403);
    EXPECT_EQ(json::parse(body)["error"]["code"], "forbidden_host");
}

TEST(Origin, HostNamesThatOnlyBeginLikeALoopbackAddressAreRefused) {
    TestServer srv(testConfig());
    const std::string port = std::to_string(srv.port());
    auto get = [&](const std::string& host) {
        return statusOf(rawHttp(srv.port(), "GET /api/v1/info HTTP/1.1\r\nHost: " + host +
                                                "\r\nConnection: close\r\n\r\n"));
    };
    // A page at 127.attacker.example rebound to 127.0.0.1 sends its own name.
    EXPECT_EQ(get("127.attacker.example:" + port), 403);
    EXPECT_EQ(get("127.0.0.1.attacker.example"), 403);
    EXPECT_EQ(get("127.1"), 403) << "only dotted quads are literals";
    EXPECT_EQ(get("[::1.evil]:" + port), 403);
    EXPECT_EQ(get("127.0.0.2:" + port), 200);
    EXPECT_EQ(get("[::1]:" + port), 200);
    EXPECT_EQ(get("LocalHost:" + port), 200);
    auto [status, body] = rawUpgrade(srv.port(), "/api/v1/stream", {{"Host", "127.x.evil"}});
    EXPECT_EQ(status, 403);
    EXPECT_TRUE(server::isLoopbackHost("127.255.0.1"));
    EXPECT_TRUE(server::isLoopbackHost("::1"));
    EXPECT_FALSE(server::isLoopbackHost("127.evil.example"));
    EXPECT_FALSE(server::isLoopbackHost("128.0.0.1"));
}

// --- 3. static files --------------------------------------------------------------------------

TEST(Static, ASiblingFolderWithTheRootsNamePrefixIsOutside) {
    const fs::path base =
        fs::temp_directory_path() / ("bodhi-static-" + std::to_string(::getpid()));
    fs::create_directories(base / "web");
    fs::create_directories(base / "web-evil");
    std::ofstream(base / "web" / "index.html") << "<h1>client</h1>";
    std::ofstream(base / "web-evil" / "secret.txt") << "secret";
    auto c = testConfig();
    c.webRoot = (base / "web").string();
    TestServer srv(c);
    for (const std::string target :
         {"../web-evil/secret.txt", "web-evil/secret.txt", "/../web-evil/secret.txt",
          "..%2fweb-evil%2fsecret.txt", "/%2e%2e/web-evil/secret.txt", "%2e%2e/web-evil/secret.txt",
          "/./../web-evil/secret.txt"}) {
        const std::string raw =
            rawHttp(srv.port(),
                    "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
        EXPECT_EQ(raw.find("secret"), std::string::npos) << target << "\n" << raw;
        EXPECT_NE(statusOf(raw), 200) << target;
    }
    EXPECT_NE(rawHttp(srv.port(), "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
                  .find("<h1>client</h1>"),
              std::string::npos);
    fs::remove_all(base);
}

// --- 4. limits --------------------------------------------------------------------------------

TEST(Limits, HeaderOverflowIs431) {
    TestServer srv;
    const std::string raw =
        rawHttp(srv.port(), "GET /api/v1/info HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " +
                                std::string(20 * 1024, 'a') + "\r\n\r\n");
    EXPECT_EQ(statusOf(raw), 431) << raw.substr(0, 200);
    EXPECT_NE(raw.find("header_too_large"), std::string::npos);
}

TEST(Limits, IdleConnectionsCannotStopHealthChecks) {
    auto c = testConfig();
    c.maxConnections = 20;
    c.maxConnectionsPerClient = 10;
    TestServer srv(c);
    net::io_context ioc;
    std::vector<tcp::socket> idle;
    for (int i = 0; i < 60; ++i) {
        idle.emplace_back(ioc);
        idle.back().connect(
            {net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(srv.port())});
    }
    std::this_thread::sleep_for(200ms);
    httplib::Client cli("127.0.0.1", srv.port());
    cli.set_keep_alive(false);
    const auto t0 = std::chrono::steady_clock::now();
    auto health = cli.Get("/api/v1/health");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
    auto render = cli.Post("/api/v1/render", R"({"width": 16, "height": 16})", "application/json");
    ASSERT_TRUE(render);
    EXPECT_EQ(render->status, 503);
    EXPECT_EQ(errorCode(render), "too_many_connections");
    EXPECT_FALSE(render->get_header_value("Retry-After").empty());
    idle.clear();
    std::this_thread::sleep_for(200ms);
    EXPECT_EQ(
        cli.Post("/api/v1/render", R"({"width": 16, "height": 16})", "application/json")->status,
        200)
        << "the slots come back when the idle connections go";
}

TEST(Limits, ConnectionLimitsFitTheDescriptorLimit) {
    server::ServerConfig c;
    EXPECT_EQ(server::fitToDescriptors(c, 1u << 20), "") << "the defaults fit a large limit";
    EXPECT_EQ(c.maxConnections, 2048);
    const std::string line = server::fitToDescriptors(c, 1024);
    EXPECT_NE(line.find("1024"), std::string::npos) << line;
    EXPECT_LE(c.maxConnections + c.probationConnections + c.refusalWaits + c.monitorConnections +
                  1 + server::kDescriptorReserve,
              1024);
    EXPECT_GE(c.probationConnections, 1);
    EXPECT_LE(c.maxConnectionsPerClient, c.maxConnections);
    server::ServerConfig tiny;
    server::fitToDescriptors(tiny, 10);
    EXPECT_GE(tiny.maxConnections, 1);
    EXPECT_GE(tiny.probationConnections, 1);
}

// Under a low `ulimit -n` the default limits would exhaust the descriptors: accept() fails with
// EMFILE and a health check waits in the backlog. A second process (its own descriptor table)
// holds 400 idle connections against a server limited to 256 descriptors.
TEST(Limits, HealthIsAnsweredWhenIdleConnectionsWouldExhaustTheDescriptors) {
    rlimit saved{};
    ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &saved), 0);
    if (saved.rlim_max < 512) GTEST_SKIP() << "hard descriptor limit below 512";
    int portPipe[2], readyPipe[2];
    ASSERT_EQ(::pipe(portPipe), 0);
    ASSERT_EQ(::pipe(readyPipe), 0);
    // Forked before any server thread exists; the child uses system calls only.
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        ::close(portPipe[1]);
        ::close(readyPipe[0]);
        rlimit more = saved;
        more.rlim_cur = std::min<rlim_t>(saved.rlim_max, 1024);
        ::setrlimit(RLIMIT_NOFILE, &more);
        int port = 0;
        if (::read(portPipe[0], &port, sizeof port) != sizeof port) ::_exit(1);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_port = htons(static_cast<std::uint16_t>(port));
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        for (int i = 0; i < 400; ++i) {
            const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
            if (fd < 0) break;
            ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
        }
        char b = 1;
        (void)!::write(readyPipe[1], &b, 1);
        (void)!::read(portPipe[0], &b, 1);  // until the parent closes the pipe
        ::_exit(0);
    }
    ::close(portPipe[0]);
    ::close(readyPipe[1]);
    rlimit low = saved;
    low.rlim_cur = 256;
    ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &low), 0);
    bool answered = false;
    int status = 0;
    {
        auto c = testConfig();
        c.maxConnectionsPerClient = 1000;  // one address for all, as behind a proxy
        TestServer srv(c);
        const auto& fitted = srv.server->config();
        EXPECT_LE(fitted.maxConnections + fitted.probationConnections + fitted.refusalWaits +
                      fitted.monitorConnections + server::kDescriptorReserve,
                  256);
        const int port = srv.port();
        EXPECT_EQ(::write(portPipe[1], &port, sizeof port), static_cast<ssize_t>(sizeof port));
        char b = 0;
        EXPECT_EQ(::read(readyPipe[0], &b, 1), 1);
        // The probation connections' second passes; then a health check finds a slot.
        std::this_thread::sleep_for(1500ms);
        const std::string raw = rawHttp(port,
                                        "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                                        "Connection: close\r\n\r\n",
                                        3s);
        status = statusOf(raw);
        answered = !raw.empty();
        ::close(portPipe[1]);
        ::waitpid(child, nullptr, 0);
    }
    ::close(readyPipe[0]);
    ::setrlimit(RLIMIT_NOFILE, &saved);
    EXPECT_TRUE(answered);
    EXPECT_EQ(status, 200);
}

TEST(Limits, SlowHeaderConnectionsAreClosedAfterTheHeaderTimeout) {
    auto c = testConfig();
    c.headerTimeoutS = 0.3;
    TestServer srv(c);
    const auto t0 = std::chrono::steady_clock::now();
    const std::string raw = rawHttp(srv.port(), "GET /api/v1/info HTTP/1.1\r\nHost: 1", 5s);
    const auto took = std::chrono::steady_clock::now() - t0;
    EXPECT_EQ(statusOf(raw), 0) << "closed without an answer";
    EXPECT_LT(took, 2s);
    EXPECT_GE(took, 250ms);
}

// The cost model predicts milliseconds from the desc (server/RenderCost.h); over
// --max-render-ms is 413 with the prediction and the budget in the message, before any render.
TEST(Limits, ARenderPredictedOverMaxRenderMsIs413WithThePredictionAndTheBudget) {
    auto c = testConfig();
    c.maxRenderMs = 2000;
    TestServer srv(c);
    httplib::Client cli("127.0.0.1", srv.port());
    auto predictedOf = [](const httplib::Result& r) {
        const std::string m = json::parse(r->body)["error"]["message"];
        const auto at = m.find("predicted ");
        return at == std::string::npos ? -1.0 : std::stod(m.substr(at + 10));
    };
    auto r = cli.Post("/api/v1/render",
                      R"({"width": 1024, "height": 1024, "quality": {"shadow_map_size": 8192},
                          "point_lights": {"count": 4096}})",
                      "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 413);
    EXPECT_EQ(errorCode(r), "too_costly");
    EXPECT_NE(r->body.find("budget of 2000 ms (--max-render-ms)"), std::string::npos) << r->body;
    EXPECT_GT(predictedOf(r), 2000.0) << r->body;
    EXPECT_EQ(srv.probe->renders, 0);
    // Supersampling renders supersample^2 the pixels: a frame within the budget at 1 is over it
    // at 2, and its prediction grows about fourfold.
    const std::string cheap = R"({"width": 256, "height": 256, "point_lights": {"count": 0},
                                  "quality": {"shadow_map_size": 64, "sky_occlusion": false)";
    auto ok = cli.Post("/api/v1/render", cheap + "}}", "application/json");
    ASSERT_EQ(ok->status, 200);
    const double at1 = std::stod(ok->get_header_value("X-Bodhi-Predicted-Ms"));
    r = cli.Post("/api/v1/render", cheap + R"(, "supersample": 4}})", "application/json");
    EXPECT_EQ(errorCode(r), "too_costly");
    EXPECT_GT(predictedOf(r), 4 * at1) << r->body;
    // The shadow map and sky occlusion count, whatever the size: a 64x64 frame with an 8192
    // map and 64 sky directions at 2048 texels is over too.
    r = cli.Post("/api/v1/render",
                 R"({"width": 64, "height": 64, "quality": {"shadow_map_size": 8192,
                     "sky_occlusion_directions": 64, "sky_occlusion_size": 2048}})",
                 "application/json");
    EXPECT_EQ(errorCode(r), "too_costly") << r->body;
    // Sessions and patches are held to the same budget, over REST and the WebSocket.
    EXPECT_EQ(cli.Post("/api/v1/sessions", R"({"desc": {"point_lights": {"count": 4096}}})",
                       "application/json")
                  ->status,
              413);
    auto s = cli.Post("/api/v1/sessions", R"({"desc": )" + cheap + "}}}", "application/json");
    ASSERT_EQ(s->status, 201) << s->body;
    const std::string id = json::parse(s->body)["id"];
    EXPECT_EQ(cli.Patch("/api/v1/sessions/" + id,
                        R"({"desc": {"width": 1024, "height": 1024, "point_lights": {"count": 4096},
                                     "quality": {"shadow_map_size": 8192}}})",
                        "application/json")
                  ->status,
              413);
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream?session=" + id), 101);
    ws.send(R"({"type": "patch", "seq": 7, "width": 1024, "height": 1024,
                "point_lights": {"count": 4096}})");
    const auto err = ws.text("error", 3s);
    ASSERT_TRUE(err);
    EXPECT_EQ((*err)["error"]["code"], "too_costly") << err->dump();
    EXPECT_EQ((*err)["seq"], 7);
    EXPECT_NE((*err)["error"]["message"].get<std::string>().find("budget of 2000 ms"),
              std::string::npos);
    const json info = json::parse(cli.Get("/api/v1/info")->body);
    EXPECT_EQ(info["limits"]["max_render_ms"], 2000.0);
    for (const char* k :
         {"max_connections", "max_connections_per_client", "max_input_rate",
          "max_sessions_per_token", "max_bytes_in_flight", "drain_seconds", "header_timeout_s"})
        EXPECT_TRUE(info["limits"].contains(k)) << k;
    EXPECT_EQ(info["auth"]["required"], false);
}

TEST(Limits, AnInputFloodIsCoalescedAndItsLastMessageStillWins) {
    auto c = testConfig();
    c.maxInputRate = 20;
    TestServer srv(c);
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    ASSERT_TRUE(ws.text("hello"));
    ws.send(R"({"type": "resize", "width": 16, "height": 16})");
    const int kFlood = 400;
    for (int i = 1; i <= kFlood; ++i)
        ws.send(R"({"type": "camera", "seq": )" + std::to_string(i) +
                R"(, "camera": {"fov_deg": )" + std::to_string(20 + i % 100) + "}}");
    // The newest camera message is applied once the rate allows: its seq comes back.
    std::optional<Message> f;
    const auto end = std::chrono::steady_clock::now() + 5s;
    do f = ws.frame(2s);
    while (f && f->header.inputSeq < kFlood && std::chrono::steady_clock::now() < end);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->header.inputSeq, static_cast<std::uint64_t>(kFlood));
    ws.send(R"({"type": "stats"})");
    auto stats = ws.text("stats", 3s);
    ASSERT_TRUE(stats);
    // One second's burst of 20 went straight through, and 20 a second more while the socket's
    // read allowance (8 x the rate) let the rest in; the others were coalesced.
    const double readSeconds = kFlood / (20.0 * server::kInputReadFactor);
    EXPECT_GE((*stats)["messages_coalesced"].get<int>(), kFlood - 20 * (2 + readSeconds))
        << stats->dump();
    httplib::Client cli("127.0.0.1", srv.port());
    const std::string metrics = cli.Get("/metrics")->body;
    EXPECT_NE(metrics.find("bodhi_ws_messages_coalesced_total"), std::string::npos);
}

// --- 7. faults --------------------------------------------------------------------------------

// A lost context (submit throws) or a GL error (FrameImage.error), with one frame at a time and
// with frames in flight as the GL renderer keeps them (submit/poll): only the failing requests.
TEST(Fault, AFailingRenderEndsOnlyItsOwnRequestWith500) {
    for (const auto& [throws, async] : {std::pair{true, false}, std::pair{false, false},
                                        std::pair{true, true}, std::pair{false, true}}) {
        SCOPED_TRACE(std::string("throws=") + (throws ? "1" : "0") +
                     " async=" + (async ? "1" : "0"));
        FakeRenderer::Options o;
        o.failExposure = 13.0f;
        o.failThrows = throws;
        o.async = async;
        o.sleepMs = 5;
        TestServer srv(testConfig(), o);
        WsClient ws;
        ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
        ws.send(R"({"type": "resize", "width": 16, "height": 16})");
        ws.send(R"({"type": "stream", "fps": 30})");
        ASSERT_TRUE(ws.frame());
        std::vector<std::future<int>> ok;
        std::vector<std::future<httplib::Result>> bad;
        for (int i = 0; i < 4; ++i) {
            ok.push_back(std::async(std::launch::async, [&, i] {
                httplib::Client c("127.0.0.1", srv.port());
                auto r = c.Post(
                    "/api/v1/render",
                    R"({"width": 16, "height": 16, "exposure": )" + std::to_string(i + 1) + "}",
                    "application/json");
                return r ? r->status : 0;
            }));
            bad.push_back(std::async(std::launch::async, [&] {
                httplib::Client c("127.0.0.1", srv.port());
                return c.Post("/api/v1/render", R"({"width": 16, "height": 16, "exposure": 13})",
                              "application/json");
            }));
        }
        for (auto& f : ok) EXPECT_EQ(f.get(), 200);
        for (auto& f : bad) {
            auto r = f.get();
            ASSERT_TRUE(r);
            EXPECT_EQ(r->status, 500);
            EXPECT_EQ(errorCode(r), "render_failed");
            EXPECT_NE(r->body.find("forced GL error"), std::string::npos);
        }
        // A session that hits it gets an error message and keeps streaming afterwards.
        ws.send(R"({"type": "light", "seq": 41, "exposure": 13})");
        auto err = ws.text("error", 3s);
        ASSERT_TRUE(err);
        EXPECT_EQ((*err)["error"]["code"], "render_failed");
        EXPECT_EQ(err->value("seq", 0), 41) << "the frame's seq, as validation errors carry";
        ws.send(R"({"type": "light", "exposure": 2})");
        EXPECT_TRUE(ws.frame());
        httplib::Client c("127.0.0.1", srv.port());
        EXPECT_EQ(c.Get("/api/v1/health")->status, 200);
    }
}

// --- 5. drain ---------------------------------------------------------------------------------

TEST(Drain, QueuedRendersAreAllAnsweredAndHealthTurns503First) {
    FakeRenderer::Options o;
    o.sleepMs = 60;
    TestServer srv(testConfig(), o);
    httplib::Client probe("127.0.0.1", srv.port());  // kept alive across the drain
    probe.set_keep_alive(true);
    ASSERT_EQ(probe.Get("/api/v1/health")->status, 200);
    std::vector<std::future<int>> renders;
    for (int i = 0; i < 10; ++i)
        renders.push_back(std::async(std::launch::async, [&, i] {
            httplib::Client c("127.0.0.1", srv.port());
            c.set_read_timeout(20, 0);
            auto r =
                c.Post("/api/v1/render",
                       R"({"width": 16, "height": 16, "exposure": )" + std::to_string(i + 1) + "}",
                       "application/json");
            return r ? r->status : 0;
        }));
    while (srv.probe->renders < 1) std::this_thread::sleep_for(1ms);
    std::this_thread::sleep_for(50ms);  // all ten queued
    auto drained = std::async(std::launch::async, [&] { return srv.server->drain(10.0); });
    std::this_thread::sleep_for(20ms);
    auto health = probe.Get("/api/v1/health");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 503);
    EXPECT_EQ(json::parse(health->body)["status"], "draining");
    EXPECT_TRUE(drained.get()) << "finished within the deadline";
    for (auto& r : renders) EXPECT_EQ(r.get(), 200);
    EXPECT_EQ(srv.probe->renders, 10);
}

TEST(Drain, NewConnectionsDuringTheDrainSeeHealth503AndWorkRefused) {
    FakeRenderer::Options o;
    o.sleepMs = 200;
    TestServer srv(testConfig(), o);
    auto slow = std::async(std::launch::async, [&] {
        httplib::Client c("127.0.0.1", srv.port());
        c.set_read_timeout(20, 0);
        auto r = c.Post("/api/v1/render", R"({"width": 16, "height": 16})", "application/json");
        return r ? r->status : 0;
    });
    while (srv.probe->renders < 1) std::this_thread::sleep_for(1ms);
    auto drained = std::async(std::launch::async, [&] { return srv.server->drain(10.0); });
    std::this_thread::sleep_for(20ms);
    // A prober that opens a new connection for every check, as load balancers do.
    const std::string health = rawHttp(
        srv.port(), "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    EXPECT_EQ(statusOf(health), 503) << health;
    EXPECT_NE(health.find("draining"), std::string::npos) << health;
    httplib::Client late("127.0.0.1", srv.port());
    auto render = late.Post("/api/v1/render", R"({"width": 16, "height": 16})", "application/json");
    ASSERT_TRUE(render);
    EXPECT_EQ(render->status, 503);
    EXPECT_EQ(errorCode(render), "shutting_down");
    EXPECT_TRUE(drained.get());
    EXPECT_EQ(slow.get(), 200);
}

TEST(Listen, LocalhostIsAHostToListenOnAndOtherNamesAreRefusedUpFront) {
    auto c = testConfig();
    c.host = "localhost";
    TestServer srv(c);
    httplib::Client cli("127.0.0.1", srv.port());
    auto r = cli.Get("/api/v1/health");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    std::string error;
    bool help = false;
    server::ServerConfig parsed;
    const char* name[] = {"serve", "--host", "bodhi.example"};
    EXPECT_FALSE(app::parseServeArgs(3, const_cast<char**>(name), parsed, error, help));
    EXPECT_NE(error.find("--host"), std::string::npos) << error;
    const char* v6[] = {"serve", "--host", "::1"};
    EXPECT_TRUE(app::parseServeArgs(3, const_cast<char**>(v6), parsed, error, help)) << error;
}

TEST(Drain, PastTheDeadlineWhatIsLeftIsAnswered503) {
    FakeRenderer::Options o;
    o.sleepMs = 150;
    TestServer srv(testConfig(), o);
    std::vector<std::future<int>> renders;
    for (int i = 0; i < 10; ++i)
        renders.push_back(std::async(std::launch::async, [&, i] {
            httplib::Client c("127.0.0.1", srv.port());
            c.set_read_timeout(20, 0);
            auto r =
                c.Post("/api/v1/render",
                       R"({"width": 16, "height": 16, "exposure": )" + std::to_string(i + 1) + "}",
                       "application/json");
            return r ? r->status : 0;
        }));
    while (srv.probe->renders < 1) std::this_thread::sleep_for(1ms);
    std::this_thread::sleep_for(50ms);
    EXPECT_FALSE(srv.server->drain(0.3));
    int ok = 0, unavailable = 0;
    for (auto& r : renders) {
        const int s = r.get();
        ok += s == 200;
        unavailable += s == 503;
    }
    EXPECT_EQ(ok + unavailable, 10) << "every accepted request got an answer";
    EXPECT_GE(ok, 1);
    EXPECT_GE(unavailable, 1);
}
