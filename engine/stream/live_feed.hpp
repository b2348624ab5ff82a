#pragma once
// A live FrameSource that a receiver thread feeds: a tracker's UDP socket, a ZeroMQ subscription,
// standard input, a CSV still being written. The receiver push()es each frame as it arrives and
// finish()es when the feed is over; each cursor (one per client) reads every frame pushed after
// it was opened, and the server's wake is called after each push.
//
// Threading: push(), finish() and addListener() from any thread (normally the receiver's); the
// cursors from the server's thread. Everything shared is under one mutex. Memory is bounded: the
// feed keeps the latest kRetainedFrames frames, and a cursor that falls further behind (a client
// held back by flow control) skips to the oldest one kept, since a live face is about now.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "stream/frame_source.hpp"

namespace facsimile::stream {

class LiveFeed final : public FrameSource {
  public:
    static constexpr std::size_t kRetainedFrames = 1024;

    explicit LiveFeed(std::string origin);

    const std::string& origin() const override { return origin_; }
    bool timed() const override { return true; }
    std::optional<std::size_t> frameCount() const override { return std::nullopt; }
    /// A cursor at the next frame to arrive.
    std::unique_ptr<FrameCursor> open() const override;
    void setWake(std::function<void()> wake) override;

    /// One more party to tell when frames arrive (e.g. a publisher reading its own cursor).
    /// Returns an id for removeListener.
    std::uint64_t addListener(std::function<void()> listener);
    void removeListener(std::uint64_t id);

    /// A new frame: its packet and its time in seconds since the feed's first frame
    /// (non-decreasing; an earlier time is raised to the previous one).
    void push(std::string packet, double seconds, int line = 0);
    /// The feed is over: cursors end once they have read what was pushed.
    void finish();

    std::uint64_t framesPushed() const;
    /// Cursors opened so far (one per client and pass): lets a test send once a client listens.
    std::uint64_t cursorsOpened() const;
    bool finished() const;

  private:
    struct State {
        mutable std::mutex mutex;
        std::deque<SourceFrame> frames;  ///< the latest kRetainedFrames
        std::uint64_t first_index = 0;   ///< index of frames.front() in the whole feed
        bool finished = false;
        double last_seconds = 0.0;
        std::function<void()> wake;
        std::vector<std::pair<std::uint64_t, std::function<void()>>> listeners;
        std::uint64_t next_listener = 1;
        std::uint64_t cursors_opened = 0;
    };
    class Cursor;
    void notify();

    const std::string origin_;
    std::shared_ptr<State> state_ = std::make_shared<State>();
};

}  // namespace facsimile::stream
