#pragma once
// `facsimile play nats://HOST:PORT/SUBJECT`: a KeyFrameSource that subscribes to a stream on NATS
// (nats_stream.hpp) directly, URL scheme "nats". PlayerSettings::host and port name the first
// cluster member, more_servers the others, subject the stream.
//
// NATS has no flow control back to the publisher, so the Receiver cannot pause it: when the
// Receiver is full its oldest key frame is dropped (counted as discarded; every frame is a whole
// face, so playback skips ahead rather than going wrong). Whenever the handoff is empty, up to
// Player Buffer Size key frames move into it, as the TCP reader does.
//
// Threading: its own thread connects, then decodes, evaluates and hands off; the library's
// subscription thread only queues the messages for it (at most kNatsInboxLimit).

#include <cstddef>
#include <memory>

#include "stream/key_frame_source.hpp"

namespace facsimile::stream {

inline constexpr std::size_t kNatsInboxLimit = 10000;

/// The "nats" entry of the source registry.
std::unique_ptr<KeyFrameSource> makeNatsReader(const KeyFrameSourceContext& context);

}  // namespace facsimile::stream
