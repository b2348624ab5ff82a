#pragma once
// `serve --follow clip.csv`: an OpenFace CSV that FeatureExtraction is still writing, served as a
// live feed, row by row through the shared OpenFaceRowReader (openface.hpp). It waits for the file
// and its header (OpenFace writes the header with the first frame), keeps a partial last line
// until its newline comes (OpenFace 2.1+ writes in buffer-sized pieces), and treats the file
// shrinking or being replaced as OpenFace's end-of-run rewrite (it truncates the file and writes
// every row again with re-predicted AUs): the feed ends there instead of playing the clip twice.
// A bad row is counted and logged with its line, and following goes on.
//
// The head and gaze baseline is causal: the median of the first baseline_seconds (a live feed
// cannot know the whole clip's), or none with BaselineMode::None.
//
// Threading: the file is read on the follower's own thread, every kFollowCheckInterval; start()
// and stop() on the owner's.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "stream/arkit_mapping.hpp"
#include "stream/source.hpp"
#include "stream/tracker_receiver.hpp"

namespace facsimile::stream {

/// How often the file is looked at for new bytes: OpenFace writes at its frame rate (30 fps at
/// most on a CPU), so a row waits at most about one frame.
inline constexpr auto kFollowCheckInterval = std::chrono::milliseconds(20);

class OpenFaceFollower final : public TrackerReceiver {
  public:
    OpenFaceFollower(std::filesystem::path path, OpenFaceOptions options, IngestLog log);
    ~OpenFaceFollower() override;

    void start() override;
    void stop() override;
    std::shared_ptr<LiveFeed> feed() const override { return feed_; }
    const TrackerCounters& counters() const override { return counters_; }
    std::string describe() const override;
    /// True once the end-of-run rewrite (or the file's replacement) has been seen.
    bool rewriteSeen() const { return rewrite_seen_; }

  private:
    void run();
    /// Reads what is new; false when following is over.
    bool poll();
    void takeLine(std::string_view line);

    const std::filesystem::path path_;
    const std::string origin_;
    OpenFaceOptions options_;
    const IngestLog log_;
    std::shared_ptr<LiveFeed> feed_;
    TrackerCounters counters_;
    std::atomic<bool> rewrite_seen_{false};

    // The following thread's own.
    struct Reading;
    std::unique_ptr<Reading> reading_;

    std::mutex mutex_;  ///< guards stopping_, with wakeup_
    std::condition_variable wakeup_;
    bool stopping_ = false;
    std::thread thread_;
    bool stopped_ = false;  ///< owner thread only
};

}  // namespace facsimile::stream
