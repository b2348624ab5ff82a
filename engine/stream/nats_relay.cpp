#include "stream/nats_relay.hpp"

#include <cmath>
#include <deque>
#include <stdexcept>

#include "facs/notation.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

namespace {
/// How often the watchdog looks at the publisher's silence: the end comes this much late at most.
constexpr auto kWatchInterval = std::chrono::milliseconds(100);
}  // namespace

struct NatsRelaySource::Buffer {
    mutable std::mutex mutex;  ///< guards everything below
    std::deque<SourceFrame> frames;
    std::uint64_t first_index{0};  ///< index of frames.front() in the stream
    NatsStreamDecoder decoder;
    NatsRelayCounters counters;
    std::chrono::steady_clock::time_point last_message{std::chrono::steady_clock::now()};

    std::uint64_t endIndex() const { return first_index + frames.size(); }
};

namespace {

class RelayCursor final : public FrameCursor {
  public:
    RelayCursor(std::shared_ptr<NatsRelaySource::Buffer> buffer, std::uint64_t next)
        : buffer_(std::move(buffer)), next_(next) {}

    Status next(SourceFrame& frame) override {
        std::lock_guard lock(buffer_->mutex);
        if (next_ < buffer_->first_index) {
            // Paused past the buffer: the frames in between are gone; every frame is whole.
            buffer_->counters.skipped_by_cursors += buffer_->first_index - next_;
            next_ = buffer_->first_index;
        }
        if (next_ < buffer_->endIndex()) {
            frame = buffer_->frames[static_cast<std::size_t>(next_ - buffer_->first_index)];
            ++next_;
            return Status::Frame;
        }
        return buffer_->counters.ended ? Status::End : Status::NotYet;
    }

  private:
    std::shared_ptr<NatsRelaySource::Buffer> buffer_;
    std::uint64_t next_;
};

}  // namespace

NatsRelaySource::NatsRelaySource(NatsAddress address, NatsRelaySettings settings, LogSink sink)
    : address_(std::move(address)),
      settings_(std::move(settings)),
      origin_(formatNatsAddress(address_)),
      sink_(std::move(sink)),
      buffer_(std::make_shared<Buffer>()) {
    if (!std::isfinite(settings_.publisher_timeout_seconds) ||
        settings_.publisher_timeout_seconds <= 0.0 || settings_.publisher_timeout_seconds > 3600.0)
        throw std::invalid_argument("publisher timeout " +
                                    shortestNumber(settings_.publisher_timeout_seconds) +
                                    " is outside (0, 3600] seconds");
}

NatsRelaySource::~NatsRelaySource() {
    {
        std::lock_guard lock(watch_mutex_);
        stopping_ = true;
    }
    watch_signal_.notify_all();
    if (watchdog_.joinable()) watchdog_.join();
    connection_.reset();  // no message handler runs after this
}

void NatsRelaySource::start() {
    if (connection_) throw std::logic_error("NatsRelaySource::start() called twice");
    connection_ = std::make_unique<NatsConnection>(address_, settings_.connection, sink_);
    {
        std::lock_guard lock(buffer_->mutex);
        buffer_->last_message = std::chrono::steady_clock::now();
    }
    connection_->subscribe([this](std::string_view data) { onMessage(data); });
    log("relaying " + origin_ + " (connected to " + connection_->connectedUrl() + ")");
    watchdog_ = std::thread([this] { watch(); });
}

std::unique_ptr<FrameCursor> NatsRelaySource::open() const {
    std::lock_guard lock(buffer_->mutex);
    const std::uint64_t end = buffer_->endIndex();
    // The latest frame, so a late joiner starts from the current face.
    return std::make_unique<RelayCursor>(buffer_, end > buffer_->first_index ? end - 1 : end);
}

void NatsRelaySource::setWake(std::function<void()> wake) {
    std::lock_guard lock(wake_mutex_);
    wake_ = std::move(wake);
}

void NatsRelaySource::wake() {
    std::lock_guard lock(wake_mutex_);
    if (wake_) wake_();
}

void NatsRelaySource::log(const std::string& line) {
    if (sink_) sink_(line);
}

NatsRelayCounters NatsRelaySource::counters() const {
    NatsRelayCounters counters;
    {
        std::lock_guard lock(buffer_->mutex);
        counters = buffer_->counters;
        counters.missed = buffer_->decoder.missed();
        counters.duplicates = buffer_->decoder.duplicates();
        counters.resyncs = buffer_->decoder.resyncs();
    }
    if (connection_) counters.reconnects = connection_->reconnects();
    return counters;
}

std::string NatsRelaySource::connectedUrl() const {
    return connection_ ? connection_->connectedUrl() : "";
}

void NatsRelaySource::onMessage(std::string_view data) {
    NatsStreamDecoder::Frame decoded;
    std::string problem;
    bool ended = false;
    bool added = false;
    {
        std::lock_guard lock(buffer_->mutex);
        if (buffer_->counters.ended) return;
        ++buffer_->counters.messages;
        buffer_->last_message = std::chrono::steady_clock::now();
        switch (buffer_->decoder.feed(data, decoded, problem)) {
            case NatsStreamDecoder::Outcome::Frame: {
                SourceFrame frame;
                frame.packet = facs::formatPacket(facs::Expression{std::move(decoded.aus)});
                frame.seconds = decoded.seconds;
                frame.line = static_cast<int>(buffer_->counters.frames % 1000000000 + 1);
                buffer_->frames.push_back(std::move(frame));
                ++buffer_->counters.frames;
                while (buffer_->frames.size() > kRelayBufferFrames) {
                    buffer_->frames.pop_front();
                    ++buffer_->first_index;
                }
                added = true;
                break;
            }
            case NatsStreamDecoder::Outcome::Ended:
                ended = true;
                break;
            case NatsStreamDecoder::Outcome::Invalid:
                ++buffer_->counters.invalid;
                break;
            case NatsStreamDecoder::Outcome::Skipped:
            case NatsStreamDecoder::Outcome::Duplicate:
                break;
        }
    }
    if (!problem.empty()) log("relay " + address_.subject + ": " + problem + "; ignored");
    if (ended) end("the publisher ended the stream");
    if (added) wake();
}

void NatsRelaySource::end(const std::string& reason) {
    std::uint64_t frames = 0;
    {
        std::lock_guard lock(buffer_->mutex);
        if (buffer_->counters.ended) return;
        buffer_->counters.ended = true;
        buffer_->counters.end_reason = reason;
        frames = buffer_->counters.frames;
    }
    log("relay " + address_.subject + ": " + reason + " after " + std::to_string(frames) +
        " frames; ending the stream for the relay's players");
    wake();
}

void NatsRelaySource::watch() {
    const auto timeout = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(settings_.publisher_timeout_seconds));
    std::unique_lock lock(watch_mutex_);
    while (!watch_signal_.wait_for(lock, kWatchInterval, [this] { return stopping_; })) {
        std::chrono::steady_clock::time_point last;
        bool ended = false;
        {
            std::lock_guard buffer_lock(buffer_->mutex);
            last = buffer_->last_message;
            ended = buffer_->counters.ended;
        }
        if (ended) continue;
        if (std::chrono::steady_clock::now() - last >= timeout) {
            const std::string server = connectedUrl();
            end("no message for " + shortestNumber(settings_.publisher_timeout_seconds) +
                " s (the publisher is gone" +
                (server.empty() ? std::string(", and NATS is unreachable") : "") + ")");
        }
    }
}

}  // namespace facsimile::stream
