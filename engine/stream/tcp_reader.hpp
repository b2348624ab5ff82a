#pragma once
// The paper's AU Reader (section 4.3): a KeyFrameSource over the plain-text TCP protocol
// (docs/protocol.md), URL scheme "tcp".
//
// On its own thread (an asio event loop) it connects, reads and reassembles packets, evaluates
// each into a key frame and keeps it in the Receiver buffer (Buffer Size), acknowledging it with
// {1}. When the Receiver becomes full it sends {-1} (before the acknowledgement, so a
// stop-and-wait server never sends into a full buffer) and stops reading the socket. Whenever the
// handoff (the Playout FIFO) is empty it moves up to Player Buffer Size key frames into it, and
// sends {-3} once the Receiver has drained to the Server Buffer Threshold. Its state is one
// ReaderPhase, owned by its thread.

#include <chrono>
#include <memory>

#include "stream/key_frame_source.hpp"

namespace facsimile::stream {

/// Where a TCP reader is in its session; each phase after Streaming is reached at most once.
enum class ReaderPhase {
    Connecting,  ///< resolving the host and connecting
    TimedOut,    ///< the connect timeout fired; the pending connect fails with "timed out"
    Streaming,   ///< connected: reading packets, sending acknowledgements and flow control
    Ending,      ///< {-2} received: writing what is queued, then closing
    Stopping,    ///< the user's stop: writing {-4} (for at most kStopFlushTimeout), then closing
    Ended,       ///< closed after {-2}
    Stopped,     ///< closed after the user's stop
    Failed,      ///< closed because the connection could not be made or died
};

/// Resolving and connecting give up after this long.
inline constexpr auto kTcpConnectTimeout = std::chrono::seconds(5);

/// The "tcp" entry of the source registry.
std::unique_ptr<KeyFrameSource> makeTcpReader(const KeyFrameSourceContext& context);

}  // namespace facsimile::stream
