#pragma once
// What the AU stream server serves: a FrameSource, read frame by frame through a cursor per
// client. A recorded file (a script or an OpenFace CSV, parsed by source.hpp) is one kind; a live
// feed (a UDP tracker, a subscription, a file still being written) is another, whose cursor says
// "not yet" until its next frame arrives and whose source then wakes the server.
//
// Threading: open() and the cursors are used on the server's thread only. A live source calls
// the wake function (setWake) from any thread whenever new frames may be there.

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "stream/source.hpp"

namespace facsimile::stream {

/// One client's position in a FrameSource.
class FrameCursor {
  public:
    enum class Status {
        Frame,   ///< `frame` holds the next frame
        NotYet,  ///< a live source has nothing new; the source wakes the server when it has
        End,     ///< the source has ended for this cursor
    };
    virtual ~FrameCursor() = default;
    /// The next frame, if any: its packet (exact wire bytes), its time (timed sources: seconds
    /// since the source's first frame, non-decreasing) and its line for messages.
    virtual Status next(SourceFrame& frame) = 0;
};

class FrameSource {
  public:
    virtual ~FrameSource() = default;
    /// File name or label, for messages.
    virtual const std::string& origin() const = 0;
    /// True when frames carry times the server should follow (an OpenFace CSV, a live tracker).
    virtual bool timed() const = 0;
    /// How many frames one pass holds, when known (a recording); nullopt for a live feed.
    virtual std::optional<std::size_t> frameCount() const = 0;
    /// A new cursor at the first frame (a live feed: at the next frame to arrive). The server
    /// opens one per client, and one more for each pass with --loop.
    virtual std::unique_ptr<FrameCursor> open() const = 0;
    /// `wake` is to be called whenever a cursor that said NotYet may have a frame. Called once,
    /// before the first open(); recorded sources never call it.
    virtual void setWake(std::function<void()> wake);
};

/// A recorded source: every frame is there from the start, and each cursor walks the same
/// frames, shared read-only.
class RecordedSource final : public FrameSource {
  public:
    explicit RecordedSource(StreamSource recording);

    const std::string& origin() const override { return recording_->origin; }
    bool timed() const override { return recording_->timed; }
    std::optional<std::size_t> frameCount() const override { return recording_->frames.size(); }
    std::unique_ptr<FrameCursor> open() const override;

    const StreamSource& recording() const { return *recording_; }

  private:
    std::shared_ptr<const StreamSource> recording_;
};

}  // namespace facsimile::stream
