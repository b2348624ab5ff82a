#pragma once
// `serve -`: MediaPipe blendshape lines (mediapipe.hpp) arriving on a file descriptor (standard
// input, from a landmarker script still running), one frame a line. A bad line is counted and
// logged with its line number, and reading goes on; the end of the input ends the feed.
// Frame times are the lines' timestamp_ms, from the first frame's.

#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "stream/arkit_mapping.hpp"
#include "stream/tracker_receiver.hpp"

namespace facsimile::stream {

class MediaPipeReceiver final : public TrackerReceiver {
  public:
    /// Reads `fd` (not closed by the receiver); `origin` names it in messages ("stdin").
    MediaPipeReceiver(int fd, std::string origin, ArkitMapping mapping, CalibratedFilter filter,
                      IngestLog log);
    ~MediaPipeReceiver() override;

    void start() override;
    void stop() override;
    std::shared_ptr<LiveFeed> feed() const override { return feed_; }
    const TrackerCounters& counters() const override { return counters_; }
    std::string describe() const override;

  private:
    void run();
    void takeLine(std::string_view line);

    const int fd_;
    const std::string origin_;
    const ArkitMapping mapping_;
    CalibratedFilter filter_;  ///< reading thread only, like the fields up to the thread
    const IngestLog log_;
    std::shared_ptr<LiveFeed> feed_;
    TrackerCounters counters_;
    int line_number_ = 0;
    std::optional<double> first_ms_;
    bool holding_ = false;
    int stop_pipe_[2] = {-1, -1};  ///< written by stop() to wake the reading thread
    std::thread thread_;
    bool stopped_ = false;  ///< owner thread only
};

}  // namespace facsimile::stream
