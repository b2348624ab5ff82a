#pragma once
// `serve SOURCE --facsvatar-out tcp://HOST:PORT`: publishes the stream in FACSvatar's format
// (facsvatar.hpp) on a ZeroMQ PUB socket that connects, as FACSvatar's input modules do to its
// bridge on 5570, so that FACSvatar's Unity and Blender front ends show a facsimile stream.
//
// It reads its own cursor of the source, at the source's pace (its frame times, or `rate_hz`);
// a live feed's frames go out as they arrive. At the end of a recording it sends FACSvatar's
// end-of-stream message (or, with `loop`, starts again).
//
// Threading: the constructor, start() and stop() on the owner's thread; publishing on its own.
// Counters are atomic.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "stream/arkit_mapping.hpp"
#include "stream/frame_source.hpp"

namespace facsimile::stream {

struct FacsvatarOutSettings {
    std::string endpoint;                ///< "tcp://127.0.0.1:5570"
    std::string topic = "facsimile.p0";  ///< FACSvatar's Unity routes on the token p0
    std::optional<double> rate_hz;       ///< overrides the source's times
    bool loop = false;
};

class FacsvatarPublisher {
  public:
    /// Throws SourceError for an untimed source without a rate (a script has no pace of its own).
    FacsvatarPublisher(std::shared_ptr<FrameSource> source, FacsvatarOutSettings settings,
                       IngestLog log);
    ~FacsvatarPublisher();
    FacsvatarPublisher(const FacsvatarPublisher&) = delete;
    FacsvatarPublisher& operator=(const FacsvatarPublisher&) = delete;

    /// Connects (throws SourceError for an endpoint ZeroMQ refuses) and starts publishing.
    void start();
    /// Ends publishing. Idempotent.
    void stop();

    std::uint64_t messagesSent() const { return sent_; }
    /// True once the end-of-stream message has gone (a recording without loop).
    bool ended() const { return ended_; }

  private:
    struct Impl;
    /// What wakes the publishing thread; shared with the feed's listener, which may still be
    /// running on the receiver's thread while the publisher goes away.
    struct Signal {
        std::mutex mutex;  ///< guards the flags below, with wakeup
        std::condition_variable wakeup;
        bool stopping = false;
        bool woken = false;
        void wake();
    };
    void run();

    std::shared_ptr<FrameSource> source_;
    const FacsvatarOutSettings settings_;
    const IngestLog log_;
    std::unique_ptr<Impl> impl_;
    std::optional<std::uint64_t> listener_;

    const std::shared_ptr<Signal> signal_ = std::make_shared<Signal>();

    std::atomic<std::uint64_t> sent_{0};
    std::atomic<bool> ended_{false};
    std::thread thread_;
    bool stopped_ = false;  ///< owner thread only
};

}  // namespace facsimile::stream
