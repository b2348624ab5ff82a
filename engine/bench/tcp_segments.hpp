#pragma once
// TCP segments a socket sent and received, from the kernel (Linux TCP_INFO): what the headers on
// the wire are counted from, acknowledgements without payload included.

#include <cstdint>
#include <optional>

namespace facsimile::bench {

struct TcpSegments {
    std::uint64_t sent{0};      ///< segments out, SYN, pure ACKs and FIN included
    std::uint64_t received{0};  ///< segments in, likewise
};

/// The counts of the connected TCP socket `fd`; nullopt where the kernel does not report them.
std::optional<TcpSegments> tcpSegments(int fd);

}  // namespace facsimile::bench
