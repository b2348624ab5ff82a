#pragma once
// A relay's source: a live FrameSource fed by a NATS subscription (nats_stream.hpp), served to
// players by the ordinary Server, so each player keeps its own cursor, Receiver flow control and
// mode, and a paused player holds up nobody else.
//
// The subscription's messages are decoded into whole AU sets (paper packets) with their source
// times and kept in a buffer of the latest kRelayBufferFrames; a cursor that falls further behind
// (a player paused that long) goes on from the oldest kept frame, which loses motion but never
// the face, since every frame is whole. A new cursor starts at the latest frame: a late joiner
// sees the current face at once. Frames appear only after the relay's first key.
//
// The stream ends for every cursor (after its remaining frames; players get {-2}) when the
// publisher sends its end, or when no message has come for `publisher_timeout_seconds` (the
// publisher vanished). The end is final: a later publisher needs a new relay.
//
// Threading: start() connects and subscribes on the caller's thread; messages are decoded on the
// subscription's thread; a watchdog thread checks the publisher's silence; open() and cursors
// are thread-safe (the Server's I/O threads); the wake is called from the subscription's thread
// and the watchdog's.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "stream/frame_source.hpp"
#include "stream/nats_connection.hpp"

namespace facsimile::stream {

inline constexpr std::size_t kRelayBufferFrames = 4096;

struct NatsRelaySettings {
    /// No message for this long ends the stream; (0, 3600]. It bounds how long players wait on
    /// a publisher that is gone, and must exceed the publisher's gaps (a failover).
    double publisher_timeout_seconds = 5.0;
    NatsConnectionSettings connection;
};

/// What the relay has seen, for logs and tests.
struct NatsRelayCounters {
    std::uint64_t messages{0};            ///< received
    std::uint64_t frames{0};              ///< decoded into the buffer
    std::uint64_t missed{0};              ///< sequence gaps (lost in a failover)
    std::uint64_t duplicates{0};          ///< dropped
    std::uint64_t invalid{0};             ///< not stream messages
    std::uint64_t resyncs{0};             ///< waits for a key after lost deltas
    std::uint64_t reconnects{0};          ///< the connection moved to another member
    std::uint64_t skipped_by_cursors{0};  ///< frames a slow cursor lost off the buffer's end
    bool ended{false};
    std::string end_reason;  ///< "the publisher ended the stream", or the silence
};

class NatsRelaySource final : public FrameSource {
  public:
    using LogSink = std::function<void(const std::string& line)>;

    /// Throws std::invalid_argument for a bad timeout.
    NatsRelaySource(NatsAddress address, NatsRelaySettings settings, LogSink sink = {});
    ~NatsRelaySource() override;

    /// Connects and subscribes. Throws NatsError naming the servers. Once.
    void start();

    const std::string& origin() const override { return origin_; }
    bool timed() const override { return true; }
    std::optional<std::size_t> frameCount() const override { return std::nullopt; }
    std::unique_ptr<FrameCursor> open() const override;
    void setWake(std::function<void()> wake) override;

    NatsRelayCounters counters() const;
    /// "nats://HOST:PORT" of the member in use, "" while reconnecting.
    std::string connectedUrl() const;

    struct Buffer;  ///< the frames and the end, shared with the cursors

  private:
    void onMessage(std::string_view data);
    void watch();
    void end(const std::string& reason);
    void wake();
    void log(const std::string& line);

    const NatsAddress address_;
    const NatsRelaySettings settings_;
    const std::string origin_;
    LogSink sink_;
    std::shared_ptr<Buffer> buffer_;

    std::mutex wake_mutex_;  ///< held while waking, so setWake({}) waits out a wake in progress
    std::function<void()> wake_;

    std::unique_ptr<NatsConnection> connection_;
    std::thread watchdog_;
    std::mutex watch_mutex_;
    std::condition_variable watch_signal_;
    bool stopping_{false};
};

}  // namespace facsimile::stream
