#include "stream/nats_reader.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "stream/nats_connection.hpp"
#include "stream/nats_stream.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

namespace {

using SteadyTime = std::chrono::steady_clock::time_point;

/// How often the reader thread looks at the silence timeout while nothing comes.
constexpr auto kTick = std::chrono::milliseconds(100);

NatsAddress addressOf(const PlayerSettings& settings) {
    NatsAddress address;
    address.servers.push_back(HostPort{settings.host, settings.port});
    for (const HostPort& more : settings.more_servers) address.servers.push_back(more);
    address.subject = settings.subject;
    return address;
}

class NatsReader final : public KeyFrameSource {
  public:
    explicit NatsReader(const KeyFrameSourceContext& context)
        : settings_(context.settings),
          handoff_(context.handoff),
          journal_(context.journal),
          playout_observer_(context.playout_observer),
          evaluator_(context.settings, context.resources),
          address_(addressOf(context.settings)) {}

    ~NatsReader() override {
        requestStop();
        join();
    }

    void start() override {
        started_.store(true);
        thread_ = std::thread([this] {
            run();
            done_.store(true);
        });
    }

    void requestStop() override {
        if (!started_.load()) return;
        {
            std::lock_guard lock(inbox_mutex_);
            stop_requested_ = true;
        }
        inbox_signal_.notify_all();
    }

    bool done() const override { return !started_.load() || done_.load(); }

    void join() override {
        if (thread_.joinable()) thread_.join();
    }

    void handoffDrained() override {
        {
            std::lock_guard lock(inbox_mutex_);
            drained_ = true;
        }
        inbox_signal_.notify_all();
    }

  private:
    void run() {
        const std::string where = formatNatsAddress(address_);
        NatsConnectionSettings connection_settings;
        try {
            connection_ = std::make_unique<NatsConnection>(
                address_, connection_settings, [this](const std::string& line) {
                    journal_.change([&](SessionJournal::State& s) {
                        s.log(LogDirection::Local, LogKind::Info, line);
                    });
                });
            connection_->subscribe([this](std::string_view data) { enqueue(data); });
        } catch (const NatsError& error) {
            connection_.reset();
            fail(error.what());
            waitForStop();
            return;
        }
        last_heard_ = std::chrono::steady_clock::now();
        journal_.change([&](SessionJournal::State& s) {
            s.last_heard = last_heard_;
            s.connection = ConnectionState::Streaming;
            s.stream_mode = "nats";
            s.log(LogDirection::Local, LogKind::Info,
                  "subscribed to " + where + " (connected to " + connection_->connectedUrl() +
                      "); waiting for a key frame");
        });
        loop();
        connection_.reset();
    }

    void enqueue(std::string_view data) {
        {
            std::lock_guard lock(inbox_mutex_);
            if (inbox_.size() >= kNatsInboxLimit) {
                inbox_.pop_front();
                ++inbox_dropped_;
            }
            inbox_.emplace_back(data);
        }
        inbox_signal_.notify_all();
    }

    void loop() {
        std::deque<std::string> batch;
        while (true) {
            bool drained = false;
            std::uint64_t dropped = 0;
            {
                std::unique_lock lock(inbox_mutex_);
                inbox_signal_.wait_for(
                    lock, kTick, [this] { return stop_requested_ || drained_ || !inbox_.empty(); });
                if (stop_requested_) break;
                batch.swap(inbox_);
                drained = std::exchange(drained_, false);
                dropped = std::exchange(inbox_dropped_, 0);
            }
            if (dropped > 0)
                note("the reader fell behind: " + std::to_string(dropped) +
                     " messages dropped before decoding");
            for (const std::string& data : batch) accept(data);
            batch.clear();
            if (drained || handoff_.empty()) refill();
            watchSilence();
        }
        userStop();
    }

    void waitForStop() {
        std::unique_lock lock(inbox_mutex_);
        inbox_signal_.wait(lock, [this] { return stop_requested_; });
        lock.unlock();
        userStop();
    }

    void accept(const std::string& data) {
        const SteadyTime arrival = std::chrono::steady_clock::now();
        last_heard_ = arrival;
        if (state_ != ConnectionState::Streaming) return;
        NatsStreamDecoder::Frame frame;
        std::string problem;
        const NatsStreamDecoder::Outcome outcome = decoder_.feed(data, frame, problem);
        journal_.change([&](SessionJournal::State& s) {
            s.counters.bytes_received += data.size();
            s.last_heard = arrival;
        });
        switch (outcome) {
            case NatsStreamDecoder::Outcome::Frame:
                break;
            case NatsStreamDecoder::Outcome::Ended:
                state_ = ConnectionState::Ended;
                journal_.change([&](SessionJournal::State& s) {
                    ++s.counters.control_codes_received;
                    s.connection = ConnectionState::Ended;
                    s.log(LogDirection::Received, LogKind::Control, data);
                    s.log(LogDirection::Local, LogKind::Info,
                          "end of the stream after " + std::to_string(accepted_) + " key frames");
                });
                return;
            case NatsStreamDecoder::Outcome::Invalid:
                journal_.change([&](SessionJournal::State& s) {
                    ++s.counters.errors;
                    ++s.counters.packets_rejected;
                    s.log(LogDirection::Received, LogKind::Error, problem);
                });
                return;
            case NatsStreamDecoder::Outcome::Skipped:
            case NatsStreamDecoder::Outcome::Duplicate:
                return;
        }
        if (decoder_.missed() != reported_missed_) {
            note(std::to_string(decoder_.missed() - reported_missed_) +
                 " messages lost in transit (a failover?); going on from the next whole face");
            reported_missed_ = decoder_.missed();
        }
        KeyFrameEvaluator::Result evaluated;
        try {
            evaluated = evaluator_.evaluate(std::move(frame.aus));
        } catch (const std::exception& error) {
            journal_.change([&](SessionJournal::State& s) {
                ++s.counters.errors;
                ++s.counters.packets_rejected;
                s.log(LogDirection::Received, LogKind::Error,
                      "cannot play '" + printable(data) + "': " + error.what());
            });
            return;
        }
        KeyFrame& key = evaluated.key;
        key.bytes = data.size();
        key.packet_number = ++accepted_;
        const double step =
            previous_seconds_ ? frame.seconds - *previous_seconds_ : settings_.speed_ms / 1000.0;
        previous_seconds_ = frame.seconds;
        key.duration = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(std::max(step, 0.0)));
        const std::string canonical = key.canonical;
        const std::string name = key.name;
        const std::size_t bytes = key.bytes;
        bool dropped_oldest = false;
        receiver_.push_back(std::move(key));
        if (receiver_.size() > static_cast<std::size_t>(settings_.buffer_size)) {
            receiver_.pop_front();
            dropped_oldest = true;
        }
        journal_.change([&](SessionJournal::State& s) {
            s.log(LogDirection::Received, LogKind::Data, data);
            for (const std::string& unit : evaluated.newly_uncalibrated)
                s.log(LogDirection::Local, LogKind::Info,
                      "AU " + unit + " is not in the AU library; it moves nothing");
            ++s.counters.packets_received;
            if (dropped_oldest) ++s.counters.packets_discarded;
            s.stats.recordReceived(canonical, name, bytes, 0.0);
            s.statsChanged();
            s.receiver_fill = receiver_.size();
            s.recordFill(handoff_.size());
        });
    }

    void refill() {
        if (!handoff_.empty() || receiver_.empty()) return;
        const std::vector<std::uint64_t> entered = moveIntoHandoff(
            receiver_, handoff_, static_cast<std::size_t>(settings_.player_buffer_size));
        journal_.change([&](SessionJournal::State& s) {
            s.receiver_fill = receiver_.size();
            s.recordFill(handoff_.size());
        });
        if (!playout_observer_) return;
        const SteadyTime now = std::chrono::steady_clock::now();
        for (std::uint64_t number : entered) playout_observer_(number, now);
    }

    void watchSilence() {
        if (state_ != ConnectionState::Streaming || settings_.silence_timeout_seconds <= 0.0)
            return;
        const double silent =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - last_heard_).count();
        if (silent < settings_.silence_timeout_seconds) return;
        const std::string server = connection_ ? connection_->connectedUrl() : "";
        fail("no message on '" + address_.subject + "' for " +
             shortestNumber(settings_.silence_timeout_seconds) + " s (the silence timeout) after " +
             std::to_string(accepted_) + " key frames: the publisher is gone" +
             (server.empty() ? std::string(", and no NATS server answers") : ""));
    }

    void note(const std::string& line) {
        journal_.change(
            [&](SessionJournal::State& s) { s.log(LogDirection::Local, LogKind::Info, line); });
    }

    void fail(const std::string& why) {
        state_ = ConnectionState::Failed;
        journal_.change([&](SessionJournal::State& s) { recordFailure(s, why); });
    }

    void userStop() {
        const std::size_t discarded = receiver_.size() + handoff_.clear();
        receiver_.clear();
        journal_.change(
            [&](SessionJournal::State& s) { recordUserStop(s, discarded, handoff_.size()); });
    }

    // ---- configuration (fixed before start) ----------------------------------------------------
    const PlayerSettings& settings_;
    KeyFrameHandoff& handoff_;
    SessionJournal& journal_;
    const PlayoutObserver& playout_observer_;
    KeyFrameEvaluator evaluator_;
    const NatsAddress address_;

    // ---- the owner's thread --------------------------------------------------------------------
    std::thread thread_;
    std::atomic<bool> started_{false};
    std::atomic<bool> done_{false};

    // ---- shared with the subscription thread and the owner, under inbox_mutex_ ---------------
    std::mutex inbox_mutex_;
    std::condition_variable inbox_signal_;
    std::deque<std::string> inbox_;
    std::uint64_t inbox_dropped_{0};
    bool stop_requested_{false};
    bool drained_{false};

    // ---- the reader thread only ----------------------------------------------------------------
    std::unique_ptr<NatsConnection> connection_;
    ConnectionState state_{ConnectionState::Streaming};
    NatsStreamDecoder decoder_;
    std::deque<KeyFrame> receiver_;
    std::optional<double> previous_seconds_;
    SteadyTime last_heard_{};
    std::uint64_t accepted_{0};
    std::uint64_t reported_missed_{0};
};

}  // namespace

std::unique_ptr<KeyFrameSource> makeNatsReader(const KeyFrameSourceContext& context) {
    return std::make_unique<NatsReader>(context);
}

}  // namespace facsimile::stream
