#include "stream/facsvatar_publisher.hpp"

#include <chrono>
#include <zmq.hpp>

#include "stream/facsvatar.hpp"
#include "stream/live_feed.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

struct FacsvatarPublisher::Impl {
    zmq::context_t context{1};
    zmq::socket_t socket{context, zmq::socket_type::pub};
};

FacsvatarPublisher::FacsvatarPublisher(std::shared_ptr<FrameSource> source,
                                       FacsvatarOutSettings settings, IngestLog log)
    : source_(std::move(source)),
      settings_(std::move(settings)),
      log_(std::move(log)),
      impl_(std::make_unique<Impl>()) {
    if (!source_->timed() && !settings_.rate_hz)
        throw SourceError("--facsvatar-out sends frames at their times: " + source_->origin() +
                          " is a script, so give it a pace with --rate HZ");
}

FacsvatarPublisher::~FacsvatarPublisher() {
    stop();
}

void FacsvatarPublisher::start() {
    try {
        impl_->socket.set(zmq::sockopt::linger, 500);  // let the last messages leave on stop
        impl_->socket.connect(settings_.endpoint);
    } catch (const zmq::error_t& error) {
        throw SourceError("--facsvatar-out " + settings_.endpoint + ": " + error.what());
    }
    if (auto live = std::dynamic_pointer_cast<LiveFeed>(source_))
        listener_ = live->addListener([signal = signal_] { signal->wake(); });
    thread_ = std::thread([this] { run(); });
}

void FacsvatarPublisher::stop() {
    if (stopped_) return;
    stopped_ = true;
    if (listener_)
        if (auto live = std::dynamic_pointer_cast<LiveFeed>(source_))
            live->removeListener(*listener_);
    {
        std::lock_guard lock(signal_->mutex);
        signal_->stopping = true;
    }
    signal_->wakeup.notify_all();
    if (thread_.joinable()) thread_.join();
    impl_->socket.close();
}

void FacsvatarPublisher::Signal::wake() {
    {
        std::lock_guard lock(mutex);
        woken = true;
    }
    wakeup.notify_all();
}

void FacsvatarPublisher::run() {
    using Clock = std::chrono::steady_clock;
    auto send = [this](const std::array<std::string, 3>& frames) {
        for (std::size_t i = 0; i < frames.size(); ++i)
            impl_->socket.send(zmq::buffer(frames[i]), i + 1 < frames.size()
                                                           ? zmq::send_flags::sndmore
                                                           : zmq::send_flags::none);
    };
    auto ticksNow = [] {
        return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                              std::chrono::system_clock::now().time_since_epoch())
                                              .count() /
                                          100);
    };
    std::unique_ptr<FrameCursor> cursor = source_->open();
    const Clock::time_point start = Clock::now();
    std::optional<double> first_seconds;
    double pass_offset = 0.0;  // source seconds before this pass (loop)
    double last_seconds = 0.0;
    std::int64_t number = 0;
    std::size_t in_pass = 0;
    // OpenFace's 17 intensity AUs always, as FACSvatar's own OpenFace modules send them; then
    // every AU the stream has used, at 0 once it ends.
    std::set<int> keys{1, 2, 4, 5, 6, 7, 9, 10, 12, 14, 15, 17, 20, 23, 25, 26, 45};
    while (true) {
        SourceFrame frame;
        const FrameCursor::Status status = cursor->next(frame);
        if (status == FrameCursor::Status::End) {
            if (settings_.loop && in_pass > 0) {
                const double gap =
                    settings_.rate_hz ? 1.0 / *settings_.rate_hz
                                      : (last_seconds - pass_offset) / static_cast<double>(in_pass);
                pass_offset = last_seconds + gap;
                in_pass = 0;
                cursor = source_->open();
                continue;
            }
            send(facsvatarEnd(settings_.topic));
            ended_ = true;
            if (log_)
                log_("facsvatar out: end of stream after " + std::to_string(sent_) + " messages");
            return;
        }
        if (status == FrameCursor::Status::NotYet) {
            Signal& signal = *signal_;
            std::unique_lock lock(signal.mutex);
            signal.wakeup.wait(lock, [&signal] { return signal.stopping || signal.woken; });
            if (signal.stopping) return;
            signal.woken = false;
            continue;
        }
        // Due at its time in the stream: the rate's, or the source's from its first frame.
        double seconds = 0.0;
        if (settings_.rate_hz) {
            seconds = static_cast<double>(number) / *settings_.rate_hz;
        } else {
            if (!first_seconds) first_seconds = frame.seconds;
            seconds = pass_offset + frame.seconds - *first_seconds;
        }
        last_seconds = seconds;
        ++in_pass;
        const auto due = start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(seconds));
        {
            Signal& signal = *signal_;
            std::unique_lock lock(signal.mutex);
            if (signal.wakeup.wait_until(lock, due, [&signal] { return signal.stopping; })) return;
        }
        facs::Expression expression;
        try {
            expression = facs::parseExpression(frame.packet);
        } catch (const facs::NotationError&) {
            continue;  // the server logs a frame that is not an AU set
        }
        for (const facs::AuActivation& unit : expression.units) keys.insert(unit.au);
        send(encodeFacsvatar(settings_.topic, ticksNow(), number, seconds, expression, keys));
        ++number;
        ++sent_;
    }
}

}  // namespace facsimile::stream
