#pragma once
// When an input came in: the kernel's receipt of its bytes and its socket read (the two are one
// time where the kernel gives no receipt). Never arrived after read: the receipt comes from
// the recv that brought the bytes (StampedStream), before the read completes.
#include <chrono>

namespace bodhi::server {

struct InputArrival {
    std::chrono::steady_clock::time_point arrived, read;
};

}  // namespace bodhi::server
