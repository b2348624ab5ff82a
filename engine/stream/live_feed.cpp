#include "stream/live_feed.hpp"

#include <algorithm>

namespace facsimile::stream {

class LiveFeed::Cursor final : public FrameCursor {
  public:
    explicit Cursor(std::shared_ptr<State> state) : state_(std::move(state)) {
        std::lock_guard lock(state_->mutex);
        index_ = state_->first_index + state_->frames.size();
        ++state_->cursors_opened;
    }

    Status next(SourceFrame& frame) override {
        std::lock_guard lock(state_->mutex);
        index_ = std::max(index_, state_->first_index);  // fell behind: skip to the oldest kept
        const std::uint64_t end = state_->first_index + state_->frames.size();
        if (index_ < end) {
            frame = state_->frames[static_cast<std::size_t>(index_ - state_->first_index)];
            ++index_;
            return Status::Frame;
        }
        return state_->finished ? Status::End : Status::NotYet;
    }

  private:
    std::shared_ptr<State> state_;
    std::uint64_t index_ = 0;
};

LiveFeed::LiveFeed(std::string origin) : origin_(std::move(origin)) {}

std::unique_ptr<FrameCursor> LiveFeed::open() const {
    return std::make_unique<Cursor>(state_);
}

void LiveFeed::setWake(std::function<void()> wake) {
    std::lock_guard lock(state_->mutex);
    state_->wake = std::move(wake);
}

std::uint64_t LiveFeed::addListener(std::function<void()> listener) {
    std::lock_guard lock(state_->mutex);
    const std::uint64_t id = state_->next_listener++;
    state_->listeners.emplace_back(id, std::move(listener));
    return id;
}

void LiveFeed::removeListener(std::uint64_t id) {
    std::lock_guard lock(state_->mutex);
    std::erase_if(state_->listeners, [id](const auto& entry) { return entry.first == id; });
}

void LiveFeed::push(std::string packet, double seconds, int line) {
    {
        std::lock_guard lock(state_->mutex);
        if (state_->finished) return;
        seconds = std::max(seconds, state_->last_seconds);
        state_->last_seconds = seconds;
        state_->frames.push_back({std::move(packet), seconds, line});
        if (state_->frames.size() > kRetainedFrames) {
            state_->frames.pop_front();
            ++state_->first_index;
        }
    }
    notify();
}

void LiveFeed::finish() {
    {
        std::lock_guard lock(state_->mutex);
        if (state_->finished) return;
        state_->finished = true;
    }
    notify();
}

std::uint64_t LiveFeed::framesPushed() const {
    std::lock_guard lock(state_->mutex);
    return state_->first_index + state_->frames.size();
}

std::uint64_t LiveFeed::cursorsOpened() const {
    std::lock_guard lock(state_->mutex);
    return state_->cursors_opened;
}

bool LiveFeed::finished() const {
    std::lock_guard lock(state_->mutex);
    return state_->finished;
}

void LiveFeed::notify() {
    // Copied under the lock, called outside it: a wake may open a cursor, which locks.
    std::function<void()> wake;
    std::vector<std::function<void()>> listeners;
    {
        std::lock_guard lock(state_->mutex);
        wake = state_->wake;
        for (const auto& entry : state_->listeners) listeners.push_back(entry.second);
    }
    if (wake) wake();
    for (const auto& listener : listeners) listener();
}

}  // namespace facsimile::stream
