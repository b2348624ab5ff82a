#pragma once
// `serve livelink://HOST:PORT`: listens for Live Link Face's UDP datagrams (livelink.hpp) and feeds
// each face, through the ARKit mapping, to the server as one AU set. A "no face" datagram holds the
// last face (nothing is pushed); a malformed one is counted and logged with its sender's address,
// and receiving goes on. Frame times are arrival times: the phone's frame numbers restart with
// the app and do not say when a frame reached us.

#include <filesystem>
#include <memory>
#include <thread>

#include "stream/arkit_mapping.hpp"
#include "stream/protocol.hpp"
#include "stream/tracker_receiver.hpp"

namespace facsimile::stream {

class LiveLinkReceiver final : public TrackerReceiver {
  public:
    /// `listen`: the UDP address (port 0 takes a free one, see port()).
    LiveLinkReceiver(HostPort listen, ArkitMapping mapping, CalibratedFilter filter, IngestLog log);
    ~LiveLinkReceiver() override;

    /// Before start(): also write every datagram as it arrives to a Live Link recording
    /// (livelink.hpp) at `path`. Throws SourceError when the file cannot be created.
    void recordTo(const std::filesystem::path& path);

    void start() override;
    void stop() override;
    std::shared_ptr<LiveFeed> feed() const override { return feed_; }
    const TrackerCounters& counters() const override { return counters_; }
    std::string describe() const override;
    /// The bound UDP port; 0 before start().
    int port() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::shared_ptr<LiveFeed> feed_;
    TrackerCounters counters_;
};

}  // namespace facsimile::stream
