#pragma once
// `serve facsvatar://HOST:PORT[/TOPIC]`: subscribes (ZeroMQ SUB, connecting, as FACSvatar's front
// ends do) to a FACSvatar stream, by default its bridge's AU output on 5571, and feeds each
// message's AU set to the server. Low-confidence frames hold the last face; a malformed message is
// counted and logged, and receiving goes on; an end-of-stream message is logged and the
// subscription stays open for the next one. Frame times are arrival times.

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "stream/arkit_mapping.hpp"
#include "stream/tracker_receiver.hpp"

namespace facsimile::stream {

class FacsvatarReceiver final : public TrackerReceiver {
  public:
    /// `endpoint`: "tcp://HOST:PORT"; `topic`: the prefix subscribed to ("" for all).
    FacsvatarReceiver(std::string endpoint, std::string topic, CalibratedFilter filter,
                      IngestLog log);
    ~FacsvatarReceiver() override;

    void start() override;
    void stop() override;
    std::shared_ptr<LiveFeed> feed() const override { return feed_; }
    const TrackerCounters& counters() const override { return counters_; }
    std::string describe() const override;
    /// End-of-stream messages seen.
    std::uint64_t streamsEnded() const { return ended_; }

  private:
    struct Impl;
    void run();

    const std::string endpoint_;
    const std::string topic_;
    CalibratedFilter filter_;  ///< receiving thread only
    const IngestLog log_;
    std::shared_ptr<LiveFeed> feed_;
    TrackerCounters counters_;
    std::atomic<std::uint64_t> ended_{0};
    std::unique_ptr<Impl> impl_;
    std::atomic<bool> stopping_{false};
    std::thread thread_;
    bool stopped_ = false;  ///< owner thread only
};

}  // namespace facsimile::stream
