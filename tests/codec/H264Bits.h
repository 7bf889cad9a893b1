#pragma once
// What the tests read out of libx264's access units.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace bodhi::test {

/// The picture parameter set's entropy_coding_mode_flag (CABAC 1, CAVLC 0) in an access unit:
/// x264's PPS has pic_parameter_set_id 0 and seq_parameter_set_id 0, each ue(v) "1", so the
/// flag is the third bit of the PPS's first byte after its NAL header. nullopt: no PPS (a unit
/// that is no IDR) or other ids.
inline std::optional<bool> ppsCabac(const std::vector<std::uint8_t>& au) {
    for (std::size_t i = 0; i + 4 < au.size(); ++i)
        if (au[i] == 0 && au[i + 1] == 0 && au[i + 2] == 1 && (au[i + 3] & 0x1f) == 8) {
            const std::uint8_t b = au[i + 4];
            if ((b & 0xc0) != 0xc0) return std::nullopt;  // ids other than 0: not parsed here
            return (b & 0x20) != 0;
        }
    return std::nullopt;
}

}  // namespace bodhi::test
