#include "stream/tcp_reader.hpp"

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <atomic>
#include <deque>
#include <optional>
#include <thread>
#include <utility>

#include "stream/encoding.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

using asio::ip::tcp;
using SteadyTime = std::chrono::steady_clock::time_point;

namespace {

/// Acknowledgements and codes waiting to be written. Only a server that stopped reading lets
/// this grow; past the limit the player gives up on it rather than buffer without bound.
constexpr std::size_t kMaxOutgoing = 4096;
/// How long a stop waits for {-4} to be written before closing anyway.
constexpr auto kStopFlushTimeout = std::chrono::milliseconds(500);
/// The first bytes of a connection, kept while no packet has come, so that a server that says
/// something in words and closes (a refusal: "server full: ...") is quoted in the failure.
constexpr std::size_t kMaxPreambleBytes = 256;

std::string_view trimmedText(std::string_view text) {
    const std::size_t first = text.find_first_not_of(" \t\r\n\f\v");
    if (first == std::string_view::npos) return {};
    return text.substr(first, text.find_last_not_of(" \t\r\n\f\v") - first + 1);
}

std::string packetCount(std::size_t packets) {
    return std::to_string(packets) + " packet" + (packets == 1 ? "" : "s");
}

struct PendingEvent {
    WireEvent event;
    SteadyTime arrival;
};

class TcpReader final : public KeyFrameSource {
  public:
    explicit TcpReader(const KeyFrameSourceContext& context)
        : settings_(context.settings),
          handoff_(context.handoff),
          journal_(context.journal),
          playout_observer_(context.playout_observer),
          evaluator_(context.settings, context.resources),
          server_(formatHostPort(settings_.host, settings_.port)) {}

    ~TcpReader() override {
        requestStop();
        join();
    }

    void start() override {
        work_.emplace(asio::make_work_guard(io_));
        started_.store(true);
        thread_ = std::thread([this] {
            run();
            done_.store(true);
        });
    }

    void requestStop() override {
        if (!started_.load() || stop_requested_.exchange(true)) return;
        asio::post(io_, [this] { userStop(); });
    }

    bool done() const override { return !started_.load() || done_.load(); }

    void join() override {
        if (thread_.joinable()) thread_.join();
    }

    void handoffDrained() override {
        asio::post(io_, [this] { refill(); });
    }

  private:
    // ---- phases -------------------------------------------------------------------------------
    bool closed() const {
        return phase_ == ReaderPhase::Ended || phase_ == ReaderPhase::Stopped ||
               phase_ == ReaderPhase::Failed;
    }
    bool stopping() const {
        return phase_ == ReaderPhase::Stopping || phase_ == ReaderPhase::Stopped;
    }
    bool endReceived() const {
        return phase_ == ReaderPhase::Ending || phase_ == ReaderPhase::Ended;
    }

    // ---- connecting ---------------------------------------------------------------------------
    void run() {
        resolver_.async_resolve(
            settings_.host, std::to_string(settings_.port),
            [this](asio::error_code ec, const tcp::resolver::results_type& results) {
                if (stopping()) return;
                if (ec) {
                    fail("cannot resolve '" + settings_.host + "': " + ec.message());
                    return;
                }
                asio::async_connect(socket_, results,
                                    [this](asio::error_code connect_ec, const tcp::endpoint&) {
                                        connect_timer_.cancel();
                                        onConnected(connect_ec);
                                    });
            });
        connect_timer_.expires_after(kTcpConnectTimeout);
        connect_timer_.async_wait([this](asio::error_code ec) {
            if (ec || phase_ != ReaderPhase::Connecting) return;
            phase_ = ReaderPhase::TimedOut;
            asio::error_code ignored;
            resolver_.cancel();
            socket_.close(ignored);
        });
        while (true) {
            try {
                io_.run();
                return;
            } catch (const std::exception& error) {
                fail(std::string("internal error in the AU Reader: ") + error.what());
            }
        }
    }

    void onConnected(asio::error_code ec) {
        if (stopping() || closed()) return;
        if (ec || phase_ == ReaderPhase::TimedOut) {
            fail("cannot connect to " + server_ + ": " +
                 (phase_ == ReaderPhase::TimedOut ? std::string("timed out") : ec.message()));
            return;
        }
        phase_ = ReaderPhase::Streaming;
        asio::error_code ignored;
        socket_.set_option(tcp::no_delay(true), ignored);
        expect_since_ = std::chrono::steady_clock::now();
        last_heard_ = expect_since_;
        journal_.change([&](SessionJournal::State& s) {
            s.last_heard = last_heard_;
            s.connection = ConnectionState::Streaming;
            s.log(LogDirection::Local, LogKind::Info, "connected to " + server_);
        });
        decoder_ = StreamDecoder(paperDuration());
        if (!settings_.extensions.empty()) sendHello();
        startRead();
        watchSilence();
    }

    // ---- silence timeout ----------------------------------------------------------------------
    /// Arms the silence timer for a timeout after the server was last heard from. It fires at
    /// most once per timeout, so reading costs nothing extra.
    void watchSilence() {
        if (settings_.silence_timeout_seconds <= 0.0 || silence_timer_armed_ ||
            phase_ != ReaderPhase::Streaming)
            return;
        silence_timer_armed_ = true;
        silence_timer_.expires_at(last_heard_ + silenceTimeout());
        silence_timer_.async_wait([this](asio::error_code ec) {
            silence_timer_armed_ = false;
            if (!ec) onSilence();
        });
    }

    void onSilence() {
        if (phase_ != ReaderPhase::Streaming) return;
        const SteadyTime now = std::chrono::steady_clock::now();
        // Paused by flow control, the server is rightly silent: the clock restarts at {-3}.
        if (paused_) {
            last_heard_ = now;
            journal_.change([&](SessionJournal::State& s) { s.last_heard = now; });
        }
        if (paused_ || now < last_heard_ + silenceTimeout()) {
            watchSilence();
            return;
        }
        fail("no data from the server for " + shortestNumber(settings_.silence_timeout_seconds) +
             " s (the silence timeout) while waiting for the stream after " +
             packetCount(packets_accepted_) + "; the connection is taken for dead");
    }

    SteadyTime::duration silenceTimeout() const {
        return std::chrono::duration_cast<SteadyTime::duration>(
            std::chrono::duration<double>(settings_.silence_timeout_seconds));
    }

    // ---- reading ------------------------------------------------------------------------------
    void startRead() {
        if (reading_ || phase_ != ReaderPhase::Streaming) return;
        reading_ = true;
        socket_.async_read_some(asio::buffer(buffer_),
                                [this](asio::error_code ec, std::size_t n) { onRead(ec, n); });
    }

    void onRead(asio::error_code ec, std::size_t bytes) {
        reading_ = false;
        if (stopping() || closed()) return;
        const SteadyTime arrival = std::chrono::steady_clock::now();
        scratch_.clear();
        if (ec) {
            assembler_.finish(scratch_);
        } else {
            assembler_.feed(std::string_view(buffer_.data(), bytes), scratch_);
            if (packets_accepted_ == 0 && preamble_.size() < kMaxPreambleBytes)
                preamble_.append(buffer_.data(),
                                 std::min(bytes, kMaxPreambleBytes - preamble_.size()));
            last_heard_ = arrival;
            journal_.change([&](SessionJournal::State& s) {
                s.counters.bytes_received += bytes;
                s.last_heard = arrival;
            });
        }
        for (WireEvent& event : scratch_) pending_.push_back({std::move(event), arrival});
        processPending();
        if (ec) {
            if (endReceived()) return;
            const std::string when = " after " + packetCount(packets_accepted_);
            // Words and no packet at all: quote them, they are likely the reason ("server full").
            std::string said;
            if (const std::string_view words = trimmedText(preamble_);
                packets_accepted_ == 0 && !words.empty() && words.find('{') == std::string::npos)
                said = "; the server said: '" + printable(words, 120) + "'";
            fail(ec == asio::error::eof
                     ? "the server closed the connection before the end of transmission" + when +
                           said
                     : "the connection was lost before the end of transmission" + when + ": " +
                           ec.message() + said);
            return;
        }
        if (pending_.empty()) startRead();
        // Otherwise the Receiver is full: leave the rest in the socket until refill() makes room.
    }

    /// Moves events into the Receiver while it has room. Not re-entered: accepting a packet may
    /// refill Playout, which calls back here; the outer loop carries on instead.
    void processPending() {
        if (processing_pending_) return;
        processing_pending_ = true;
        while (!pending_.empty() && !stopping()) {
            // Whatever becomes a key frame waits while the Receiver is full, so a server that
            // ignores {-1} fills the kernel's buffer, not ours.
            const WireEvent& next = pending_.front().event;
            if ((next.kind == WireEvent::Kind::Data ||
                 (next.kind == WireEvent::Kind::Extension &&
                  next.extension.type == ExtensionPacket::Type::Timed)) &&
                receiver_.size() >= static_cast<std::size_t>(settings_.buffer_size))
                break;
            PendingEvent item = std::move(pending_.front());
            pending_.pop_front();
            const WireEvent& event = item.event;
            if (event.isPacket()) ++data_packets_seen_;
            if (event.kind == WireEvent::Kind::Data) {
                acceptData(event, decoder_.paper(event.expression), item.arrival);
            } else if (event.kind == WireEvent::Kind::Extension) {
                acceptExtension(event, item.arrival);
            } else if (event.kind == WireEvent::Kind::Control) {
                // The assembler yields only {-2} from a server.
                phase_ = ReaderPhase::Ending;
                journal_.change([&](SessionJournal::State& s) {
                    ++s.counters.control_codes_received;
                    s.connection = ConnectionState::Ended;
                    s.log(LogDirection::Received, LogKind::Control, event.text);
                    s.log(LogDirection::Local, LogKind::Info,
                          "end of transmission after " + std::to_string(packets_accepted_) +
                              " packets");
                });
                pending_.clear();
                closeWhenFlushed();
            } else {
                journal_.change([&](SessionJournal::State& s) {
                    ++s.counters.errors;
                    if (event.isPacket()) ++s.counters.packets_rejected;
                    s.log(LogDirection::Received, LogKind::Error, event.reason);
                });
                // A rejected packet is still a packet received: acknowledge it so that a
                // stop-and-wait server goes on with the next one.
                if (event.isPacket()) send(ControlCode::Ack);
            }
        }
        processing_pending_ = false;
    }

    /// An accept or a timed frame. A timed frame the decoder refuses (none was negotiated, or its
    /// time goes back) is rejected and acknowledged like any bad packet.
    void acceptExtension(const WireEvent& event, SteadyTime arrival) {
        std::string problem;
        try {
            if (event.extension.type == ExtensionPacket::Type::Timed) {
                if (settings_.extensions.empty())
                    throw DecodeError("a timed frame, but this player offered no extension");
                acceptData(event, decoder_.timed(event.extension), arrival);
                return;
            }
            if (event.extension.type == ExtensionPacket::Type::Accept) {
                if (settings_.extensions.empty())
                    throw DecodeError("an accept, but this player offered no extension");
                const StreamMode mode = event.extension.mode;
                if (mode != StreamMode::Full &&
                    std::find(settings_.extensions.begin(), settings_.extensions.end(), mode) ==
                        settings_.extensions.end())
                    throw DecodeError("the server accepted '" + std::string(streamModeName(mode)) +
                                      "', which this player did not offer");
                decoder_.accept(event.extension);
                journal_.change([&](SessionJournal::State& s) {
                    s.stream_mode = streamModeName(mode);
                    ++s.counters.control_codes_received;
                    s.log(LogDirection::Received, LogKind::Control, event.text);
                    s.log(LogDirection::Local, LogKind::Info,
                          mode == StreamMode::Full
                              ? "the server sends the paper's packets (no extension)"
                              : "the server sends the " + std::string(streamModeName(mode)) +
                                    " extension: timed frames");
                });
                return;
            }
            problem = "a hello from the server";
        } catch (const DecodeError& error) {
            problem = error.what();
        }
        journal_.change([&](SessionJournal::State& s) {
            ++s.counters.errors;
            if (event.isPacket()) ++s.counters.packets_rejected;
            s.log(LogDirection::Received, LogKind::Error,
                  "cannot play packet '" + printable(event.text) + "': " + problem);
        });
        if (event.isPacket()) send(ControlCode::Ack);
    }

    /// Evaluates a decoded key frame into the Receiver, or rejects it.
    void acceptData(const WireEvent& event, StreamDecoder::KeyFrame decoded, SteadyTime arrival) {
        KeyFrameEvaluator::Result evaluated;
        try {
            evaluated = evaluator_.evaluate(std::move(decoded.aus));
        } catch (const std::exception& error) {
            journal_.change([&](SessionJournal::State& s) {
                ++s.counters.errors;
                ++s.counters.packets_rejected;
                s.log(LogDirection::Received, LogKind::Error,
                      "cannot play packet '" + printable(event.text) + "': " + error.what());
            });
            send(ControlCode::Ack);
            return;
        }
        KeyFrame& key = evaluated.key;
        key.bytes = event.bytes;
        key.duration = decoded.duration;
        key.packet_number = data_packets_seen_;
        if (decoder_.mode() == StreamMode::Live && decoded.seconds) {
            key.live = decoder_.predictor();
            key.source_seconds = *decoded.seconds;
        }
        // Packets that came in one read with an earlier one were already waiting: 0.
        const double receive_seconds =
            std::max(0.0, std::chrono::duration<double>(arrival - expect_since_).count());
        ++packets_accepted_;
        const std::string canonical = key.canonical;
        const std::string name = key.name;
        const std::size_t bytes = key.bytes;
        receiver_.push_back(std::move(key));
        const bool pause =
            receiver_.size() >= static_cast<std::size_t>(settings_.buffer_size) && !paused_;
        if (pause) paused_ = true;
        journal_.change([&](SessionJournal::State& s) {
            s.log(LogDirection::Received, LogKind::Data, event.text);
            for (const std::string& unit : evaluated.newly_uncalibrated)
                s.log(LogDirection::Local, LogKind::Info,
                      "AU " + unit + " is not in the AU library; it moves nothing");
            ++s.counters.packets_received;
            s.stats.recordReceived(canonical, name, bytes, receive_seconds);
            s.statsChanged();
            s.receiver_fill = receiver_.size();
            if (pause) {
                s.paused_by_flow_control = true;
                ++s.counters.pauses;
                s.recordFlow(true);
            }
            s.recordFill(handoff_.size());
        });
        // Pause first: TCP keeps the order, so the server sees the pause before the
        // acknowledgement that would let it send the next packet.
        if (pause) send(ControlCode::Pause);
        send(ControlCode::Ack);
        if (handoff_.empty()) refill();
    }

    /// player_buffer_state is 0: moves up to Player Buffer Size key frames to Playout, then
    /// resumes the server if the Receiver has drained to the threshold.
    void refill() {
        if (stopping()) return;
        if (!handoff_.empty() || receiver_.empty()) return;
        const std::vector<std::uint64_t> entered = moveIntoHandoff(
            receiver_, handoff_, static_cast<std::size_t>(settings_.player_buffer_size));
        const bool resume = paused_ && receiver_.size() <= settings_.resumeFill() &&
                            phase_ == ReaderPhase::Streaming;
        if (resume) paused_ = false;
        journal_.change([&](SessionJournal::State& s) {
            s.receiver_fill = receiver_.size();
            if (resume) {
                s.paused_by_flow_control = false;
                ++s.counters.resumes;
                s.recordFlow(false);
            }
            s.recordFill(handoff_.size());
        });
        if (playout_observer_ && !entered.empty()) {
            const SteadyTime now = std::chrono::steady_clock::now();
            for (std::uint64_t number : entered) playout_observer_(number, now);
        }
        if (resume) send(ControlCode::Resume);
        processPending();
        if (pending_.empty()) startRead();
    }

    // ---- writing ------------------------------------------------------------------------------
    /// The hello offering settings.extensions: the first bytes on the connection.
    void sendHello() {
        const std::string packet = helloPacket(settings_.extensions);
        journal_.change([&](SessionJournal::State& s) {
            s.counters.bytes_sent += packet.size();
            s.log(LogDirection::Sent, LogKind::Control, packet);
        });
        outgoing_.push_back(packet);
        write();
    }

    Clock::duration paperDuration() const {
        return std::chrono::duration_cast<Clock::duration>(
            std::chrono::milliseconds(settings_.speed_ms));
    }

    /// Acknowledgements are held until ack_every of them are owed (or ack_delay passes, or
    /// another control code goes out, which must not overtake them), then sent together.
    void send(ControlCode code) {
        if (phase_ != ReaderPhase::Streaming) return;
        if (code == ControlCode::Ack) {
            ++acks_held_;
            if (acks_held_ < static_cast<std::size_t>(settings_.ack_every)) {
                watchAckDelay();
                return;
            }
            flushAcks();
            return;
        }
        flushAcks();
        sendNow(code, 1);
    }

    void flushAcks() {
        if (acks_held_ == 0 || phase_ != ReaderPhase::Streaming) return;
        const std::size_t count = std::exchange(acks_held_, 0);
        sendNow(ControlCode::Ack, count);
    }

    /// At most ack_delay after an acknowledgement was held, what is held goes out. The timer is
    /// not cancelled by an earlier flush: it then flushes what was held since, sooner still.
    void watchAckDelay() {
        if (ack_timer_armed_) return;
        ack_timer_armed_ = true;
        ack_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(settings_.ack_delay_seconds)));
        ack_timer_.async_wait([this](asio::error_code ec) {
            ack_timer_armed_ = false;
            if (!ec) flushAcks();
        });
    }

    /// `count` copies of `code` in one write (one segment with TCP_NODELAY).
    void sendNow(ControlCode code, std::size_t count) {
        const std::string_view packet = controlPacket(code);
        // An acknowledgement or a resume lets the server send: the next receive time runs from
        // here. After a resume the server may speak again: the silence timeout runs from here.
        if (code == ControlCode::Ack || code == ControlCode::Resume)
            expect_since_ = std::chrono::steady_clock::now();
        if (code == ControlCode::Resume) last_heard_ = expect_since_;
        journal_.change([&](SessionJournal::State& s) {
            s.counters.bytes_sent += packet.size() * count;
            if (code == ControlCode::Ack) s.counters.acks_sent += count;
            for (std::size_t i = 0; i < count; ++i)
                s.log(LogDirection::Sent, LogKind::Control, std::string(packet));
            if (code == ControlCode::Resume) s.last_heard = last_heard_;
        });
        std::string bytes;
        for (std::size_t i = 0; i < count; ++i) bytes += packet;
        outgoing_.push_back(std::move(bytes));
        if (outgoing_.size() > kMaxOutgoing) {
            fail("the server has stopped reading: " + std::to_string(outgoing_.size()) +
                 " control packets are waiting to be sent");
            return;
        }
        write();
    }

    void write() {
        if (writing_ || outgoing_.empty() || closed()) return;
        writing_ = true;
        asio::async_write(socket_, asio::buffer(outgoing_.front()),
                          [this](asio::error_code ec, std::size_t) { onWritten(ec); });
    }

    void onWritten(asio::error_code ec) {
        writing_ = false;
        if (closed()) return;
        if (ec) {
            if (!endReceived() && !stopping())
                fail("connection lost while sending: " + ec.message());
            else
                closeSocket();
            return;
        }
        outgoing_.pop_front();
        if (!outgoing_.empty()) {
            write();
        } else if (phase_ == ReaderPhase::Ending || phase_ == ReaderPhase::Stopping) {
            closeSocket();
        }
    }

    /// In Ending or Stopping: closes once everything queued has been written (at once if
    /// nothing is).
    void closeWhenFlushed() {
        if (!writing_) closeSocket();
    }

    /// Closes the socket and enters the closed phase that follows the current one.
    void closeSocket() {
        if (closed()) return;
        phase_ = phase_ == ReaderPhase::Ending     ? ReaderPhase::Ended
                 : phase_ == ReaderPhase::Stopping ? ReaderPhase::Stopped
                                                   : ReaderPhase::Failed;
        asio::error_code ignored;
        socket_.shutdown(tcp::socket::shutdown_both, ignored);
        socket_.close(ignored);
        stop_timer_.cancel();
        silence_timer_.cancel();
        ack_timer_.cancel();
    }

    /// Connection failed or died: play what there is, report why.
    void fail(const std::string& why) {
        // Events already read stay pending: refill() still plays them.
        closeSocket();
        journal_.change([&](SessionJournal::State& s) { recordFailure(s, why); });
    }

    /// The user's stop, and the destructor's: on the reader thread.
    void userStop() {
        const bool was_streaming = phase_ == ReaderPhase::Streaming;
        if (!closed()) phase_ = ReaderPhase::Stopping;
        resolver_.cancel();
        connect_timer_.cancel();
        pending_.clear();
        const std::size_t discarded = receiver_.size() + handoff_.clear();
        receiver_.clear();
        paused_ = false;
        journal_.change(
            [&](SessionJournal::State& s) { recordUserStop(s, discarded, handoff_.size()); });
        if (was_streaming) {
            // Written directly: send() refuses once the stop has begun.
            const std::string_view packet = controlPacket(ControlCode::Stop);
            journal_.change([&](SessionJournal::State& s) {
                s.counters.bytes_sent += packet.size();
                s.log(LogDirection::Sent, LogKind::Control, std::string(packet));
            });
            outgoing_.emplace_back(packet);
            write();
            closeWhenFlushed();
            stop_timer_.expires_after(kStopFlushTimeout);
            stop_timer_.async_wait([this](asio::error_code ec) {
                if (!ec) closeSocket();
            });
        } else {
            closeSocket();
        }
        work_.reset();
    }

    // ---- configuration (fixed before start) ----------------------------------------------------
    const PlayerSettings& settings_;
    KeyFrameHandoff& handoff_;
    SessionJournal& journal_;
    const PlayoutObserver& playout_observer_;
    KeyFrameEvaluator evaluator_;
    const std::string server_;

    // ---- the owner's thread --------------------------------------------------------------------
    std::thread thread_;
    std::atomic<bool> started_{false};
    std::atomic<bool> stop_requested_{false};
    std::atomic<bool> done_{false};

    // ---- the reader thread only
    // ------------------------------------------------------------------
    asio::io_context io_;
    std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work_;
    tcp::resolver resolver_{io_};
    tcp::socket socket_{io_};
    asio::steady_timer connect_timer_{io_};
    asio::steady_timer stop_timer_{io_};
    asio::steady_timer silence_timer_{io_};
    asio::steady_timer ack_timer_{io_};
    ReaderPhase phase_ = ReaderPhase::Connecting;
    std::deque<KeyFrame> receiver_;  ///< the Receiver buffer, at most Buffer Size
    bool paused_ = false;            ///< {-1} sent, no {-3} since
    SteadyTime last_heard_{};        ///< published as SessionJournal::State::last_heard
    SteadyTime expect_since_{};      ///< when the server was last let send (receive times)
    std::string preamble_;           ///< the first bytes, while no packet has been accepted
    PacketAssembler assembler_{Sender::Server};
    std::array<char, 4096> buffer_{};
    std::vector<WireEvent> scratch_;
    std::deque<PendingEvent> pending_;  ///< events read but not yet taken: bounded by one read
    std::deque<std::string> outgoing_;
    std::size_t packets_accepted_ = 0;
    std::uint64_t data_packets_seen_ = 0;  ///< data packets on the connection, rejected ones too
    StreamDecoder decoder_{Clock::duration::zero()};
    // I/O in flight (each at most one at a time), not phases.
    bool reading_ = false;
    bool writing_ = false;
    bool processing_pending_ = false;
    bool silence_timer_armed_ = false;
    bool ack_timer_armed_ = false;
    std::size_t acks_held_ = 0;  ///< acknowledgements owed, not yet sent (ack_every)
};

}  // namespace

std::unique_ptr<KeyFrameSource> makeTcpReader(const KeyFrameSourceContext& context) {
    return std::make_unique<TcpReader>(context);
}

}  // namespace facsimile::stream
