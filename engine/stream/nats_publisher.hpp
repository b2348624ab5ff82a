#pragma once
// `facsimile serve SOURCE --publish nats://HOST:PORT/SUBJECT`: sends a FrameSource's frames to a
// NATS subject at the source's pace (its timestamps, or a rate), in the mode asked for
// (nats_stream.hpp: keys in full; deltas and a key every key interval in changes and keyframes),
// and an end message when the source ends (never with `loop`).
//
// Threading: start() connects on the caller's thread, then one publisher thread reads the source
// through its own cursor and publishes. stop() and the counters are thread-safe. A live source
// with nothing new is looked at again every kLivePollInterval (the publisher does not take the
// source's wake, which belongs to the server).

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

#include "stream/encoding.hpp"
#include "stream/frame_source.hpp"
#include "stream/nats_connection.hpp"

namespace facsimile::stream {

inline constexpr auto kLivePollInterval = std::chrono::milliseconds(10);

struct NatsPublisherSettings {
    /// full: every frame a key; changes, keyframes: deltas of that mode, and keys as below;
    /// live is refused (std::invalid_argument): subscribers do not predict.
    EncoderSettings encoding;
    std::optional<double> rate_hz;  ///< fixed pace; otherwise the source's timestamps
    bool loop = false;              ///< start the source again instead of ending the stream
    /// changes, keyframes: seconds of source time between keys, the longest a late joiner waits
    /// for its first face. (0, 60].
    double key_interval_seconds = 1.0;
    NatsConnectionSettings connection;

    static constexpr double kMaxKeyIntervalSeconds = 60.0;
};

class NatsPublisher {
  public:
    using LogSink = std::function<void(const std::string& line)>;

    /// Throws std::invalid_argument naming the setting: a bad key interval or encoding, or an
    /// untimed source without a rate.
    NatsPublisher(std::shared_ptr<FrameSource> source, NatsAddress address,
                  NatsPublisherSettings settings, LogSink sink = {});
    ~NatsPublisher();
    NatsPublisher(const NatsPublisher&) = delete;
    NatsPublisher& operator=(const NatsPublisher&) = delete;

    /// Connects (throws NatsError naming the servers), then publishes on its thread. Once.
    void start();
    /// Stops publishing (no end message: the stream did not end) and joins. Idempotent.
    void stop();

    std::uint64_t messagesPublished() const { return published_.load(); }
    std::uint64_t keysPublished() const { return keys_.load(); }
    /// True once the source ended and the end message went out.
    bool finished() const { return finished_.load(); }
    /// The run id at the start of every message.
    const std::string& publisherId() const { return id_; }

  private:
    void run();
    /// Waits until `due` or a stop; false on a stop.
    bool waitUntil(std::chrono::steady_clock::time_point due);
    void send(const NatsMessage& message);
    void log(const std::string& line);

    const std::shared_ptr<FrameSource> source_;
    const NatsAddress address_;
    const NatsPublisherSettings settings_;
    const std::string id_;
    LogSink sink_;
    std::unique_ptr<NatsConnection> connection_;
    std::thread thread_;
    std::uint64_t sequence_{0};  ///< publisher thread only

    std::mutex stop_mutex_;
    std::condition_variable stop_signal_;
    bool stop_requested_{false};
    std::atomic<std::uint64_t> published_{0};
    std::atomic<std::uint64_t> keys_{0};
    std::atomic<bool> finished_{false};
};

}  // namespace facsimile::stream
