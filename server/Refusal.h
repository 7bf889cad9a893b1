#pragma once
// Owns what a connection over every limit (ConnectionTracker's reserves included) gets: its
// first bytes decide (a health or metrics request takes a monitoring slot and is answered by
// the API; anything else, or nothing within kRefusalWaitMs, a 503 written without waiting),
// and the answers the listener gives its backlog when it closes.
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "server/Http.h"
#include "server/NetServices.h"

namespace bodhi::server {

/// Whether a connection's first bytes ask for what is answered over every limit.
bool asksForMonitoring(std::string_view first);

/// The whole HTTP/1.1 answer to a refused connection whose first bytes are `first`: a health
/// check gets the server's state (200 ok while `healthy`, else 503 draining), anything else
/// 503 with `refusal` as its JSON error and its Retry-After.
std::string refusalResponse(std::string_view first, bool healthy, const ApiError& refusal);

/// Answers `socket` with refusalResponse from what it already sent (no waiting: it costs one
/// accept) and closes it.
void refuse(boost::asio::ip::tcp::socket& socket, bool healthy, const ApiError& refusal);

/// A connection over every limit whose first bytes are in (peeked, so they stay in the socket):
/// a health or metrics request takes a monitoring slot and is answered by the API, anything
/// else is refused. False, with the socket untouched, while nothing has arrived and the call
/// is not `final`.
bool answerOverLimit(boost::asio::ip::tcp::socket& socket, NetServices& s,
                     const std::string& address, bool final);

/// A connection over every limit that has sent nothing yet, waiting up to kRefusalWaitMs for
/// its first bytes (answerOverLimit then decides). Holds one of ConnectionTracker's refusal
/// waits until it is destroyed.
class RefusalWait : public std::enable_shared_from_this<RefusalWait> {
public:
    RefusalWait(boost::asio::ip::tcp::socket&& socket, NetServices& s, std::string address);
    ~RefusalWait();
    void start();

private:
    void decide();

    boost::asio::ip::tcp::socket mSocket;
    boost::asio::steady_timer mTimer;
    NetServices& mS;
    std::string mAddress;
    bool mDecided = false;
};

}  // namespace bodhi::server
