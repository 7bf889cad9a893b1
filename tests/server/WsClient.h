#pragma once
// A Beast WebSocket client for the stream tests, with read timeouts (async read + run_for on a
// private io_context), plus a raw upgrade request for declined handshakes.
#include <gtest/gtest.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "codec/ImageCodec.h"
#include "protocol/Stream.h"

namespace bodhi::test {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;
using nlohmann::json;
using namespace std::chrono_literals;

struct Message {
    bool binary = false;
    std::string data;
    protocol::FrameHeader header;  ///< binary only
    std::span<const std::uint8_t> payload() const {
        return {reinterpret_cast<const std::uint8_t*>(data.data()) + protocol::kFrameHeaderSize,
                data.size() - protocol::kFrameHeaderSize};
    }
};

// A Beast WebSocket client with read timeouts (async read + run_for on a private io_context).
class WsClient {
public:
    /// Connects and upgrades; returns the HTTP status of the handshake (101 on success).
    int connect(int port, const std::string& target, int receiveBuffer = 0) {
        tcp::socket& sock = beast::get_lowest_layer(mWs).socket();
        sock.open(tcp::v4());
        if (receiveBuffer > 0)
            sock.set_option(net::socket_base::receive_buffer_size(receiveBuffer));
        sock.connect({net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
        websocket::response_type res;
        beast::error_code ec;
        mWs.set_option(
            websocket::stream_base::decorator([h = headers](websocket::request_type& req) {
                for (const auto& [k, v] : h) req.set(k, v);
            }));
        mWs.handshake(res, "127.0.0.1:" + std::to_string(port), target, ec);
        mHandshakeBody = res.body();
        mSubprotocol = std::string(res[beast::http::field::sec_websocket_protocol]);

        return static_cast<int>(res.result_int());
    }
    const std::string& handshakeBody() const { return mHandshakeBody; }
    /// The TCP socket (TCP_INFO for tests of how frames arrive).
    int nativeSocket() { return beast::get_lowest_layer(mWs).socket().native_handle(); }
    /// The Sec-WebSocket-Protocol the server answered with.
    const std::string& subprotocol() const { return mSubprotocol; }
    /// Sent with the upgrade request (set before connect()).
    std::vector<std::pair<std::string, std::string>> headers;

    void send(const std::string& text) {
        mWs.text(true);
        mWs.write(net::buffer(text));
    }
    void sendBinary(const std::string& data) {
        mWs.binary(true);
        mWs.write(net::buffer(data));
    }

    std::optional<Message> read(std::chrono::milliseconds timeout = 5000ms) {
        bool done = false;
        beast::error_code ec;
        mWs.async_read(mBuf, [&](beast::error_code e, std::size_t) {
            ec = e;
            done = true;
        });
        mIoc.restart();
        mIoc.run_for(timeout);
        if (!done) {
            beast::get_lowest_layer(mWs).cancel();
            mIoc.restart();
            mIoc.run();
            mBroken = true;
            return std::nullopt;
        }
        if (ec) return std::nullopt;
        Message m;
        m.binary = mWs.got_binary();
        m.data = beast::buffers_to_string(mBuf.data());
        mBuf.consume(mBuf.size());
        if (m.binary) {
            auto h = protocol::decodeFrameHeader(
                {reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
            EXPECT_TRUE(h) << "binary message without a valid BODH header";
            if (h) m.header = *h;
        }
        return m;
    }

    /// Next binary frame; text messages on the way are collected in texts.
    std::optional<Message> frame(std::chrono::milliseconds timeout = 5000ms) {
        const auto end = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < end) {
            auto m = read(std::chrono::duration_cast<std::chrono::milliseconds>(
                end - std::chrono::steady_clock::now()));
            if (!m) return std::nullopt;
            if (m->binary) return m;
            texts.push_back(json::parse(m->data));
        }
        return std::nullopt;
    }

    /// The first frame that reflects input `seq` or a later one (older frames are skipped).
    std::optional<Message> frameFor(std::uint64_t seq, std::chrono::milliseconds timeout = 5000ms) {
        std::optional<Message> f;
        do f = frame(timeout);
        while (f && f->header.inputSeq < seq);
        return f;
    }

    /// Next text message of `type` (binary frames on the way are skipped).
    std::optional<json> text(const std::string& type, std::chrono::milliseconds timeout = 5000ms) {
        for (auto it = texts.begin(); it != texts.end(); ++it)
            if ((*it)["type"] == type) {
                json j = *it;
                texts.erase(it);
                return j;
            }
        const auto end = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < end) {
            auto m = read(std::chrono::duration_cast<std::chrono::milliseconds>(
                end - std::chrono::steady_clock::now()));
            if (!m) return std::nullopt;
            if (m->binary) continue;
            json j = json::parse(m->data);
            if (j["type"] == type) return j;
            texts.push_back(j);
        }
        return std::nullopt;
    }

    std::vector<json> texts;

private:
    net::io_context mIoc;
    websocket::stream<beast::tcp_stream> mWs{mIoc};
    beast::flat_buffer mBuf;
    std::string mHandshakeBody;
    std::string mSubprotocol;
    bool mBroken = false;
};

// Beast's client does not hand back a declined handshake's response: send the upgrade by hand.
inline std::pair<int, std::string> rawUpgrade(
    int port, const std::string& target,
    const std::vector<std::pair<std::string, std::string>>& headers = {}) {
    namespace http = beast::http;
    net::io_context ioc;
    tcp::socket sock(ioc);
    sock.connect({net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
    http::request<http::empty_body> req(http::verb::get, target, 11);
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::upgrade, "websocket");
    req.set(http::field::connection, "Upgrade");
    req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
    req.set(http::field::sec_websocket_version, "13");
    for (const auto& [k, v] : headers) req.set(k, v);
    http::write(sock, req);
    beast::flat_buffer buf;
    http::response<http::string_body> res;
    http::read(sock, buf, res);
    return {static_cast<int>(res.result_int()), res.body()};
}

inline codec::DecodedImage decode(const Message& m) {
    return codec::decodeJpeg(m.payload());
}

}  // namespace bodhi::test
