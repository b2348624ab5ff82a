#include "stream/frame_source.hpp"

namespace facsimile::stream {

namespace {

class RecordingCursor final : public FrameCursor {
  public:
    explicit RecordingCursor(std::shared_ptr<const StreamSource> recording)
        : recording_(std::move(recording)) {}

    Status next(SourceFrame& frame) override {
        if (index_ >= recording_->frames.size()) return Status::End;
        frame = recording_->frames[index_++];
        return Status::Frame;
    }

  private:
    std::shared_ptr<const StreamSource> recording_;
    std::size_t index_ = 0;
};

}  // namespace

void FrameSource::setWake(std::function<void()>) {}

RecordedSource::RecordedSource(StreamSource recording)
    : recording_(std::make_shared<const StreamSource>(std::move(recording))) {}

std::unique_ptr<FrameCursor> RecordedSource::open() const {
    return std::make_unique<RecordingCursor>(recording_);
}

}  // namespace facsimile::stream
