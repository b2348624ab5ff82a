// Built on its own (no unity batch, no precompiled asio): the kernel's <linux/tcp.h> has the
// segment counters, and it cannot share a translation unit with glibc's <netinet/tcp.h>.
#include "bench/tcp_segments.hpp"

#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstddef>

namespace facsimile::bench {

std::optional<TcpSegments> tcpSegments(int fd) {
    tcp_info info{};
    socklen_t size = sizeof info;
    if (getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &size) != 0) return std::nullopt;
    // Kernels before 4.2 return a shorter structure without the counters.
    if (size < offsetof(tcp_info, tcpi_segs_in) + sizeof info.tcpi_segs_in) return std::nullopt;
    return TcpSegments{info.tcpi_segs_out, info.tcpi_segs_in};
}

}  // namespace facsimile::bench
