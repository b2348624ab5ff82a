#include "stream/server.hpp"

#include <pthread.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "facs/notation.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

using asio::ip::tcp;
using SteadyTime = std::chrono::steady_clock::time_point;
using SteadyDuration = std::chrono::steady_clock::duration;

namespace {

/// Finished clients kept for clients(), so the GUI can show how they ended.
constexpr std::size_t kFinishedClientsKept = 256;
/// After {-2}, how long to wait for the client to close before closing ourselves.
constexpr auto kLingerAfterEnd = std::chrono::seconds(5);
/// Interval used between the last and the first frame of a looped single-frame timed source.
constexpr double kFallbackFrameSeconds = 0.04;

std::string endpointText(const tcp::endpoint& endpoint) {
    return formatHostPort(endpoint.address().to_string(), endpoint.port());
}

/// How long a refused client has to read the refusal line before its connection is closed.
constexpr auto kRefusalLinger = std::chrono::seconds(2);
/// Refused connections still lingering; past this a refused client is closed without a word.
constexpr std::size_t kMaxLingeringRefusals = 64;

SteadyDuration secondsToDuration(double seconds) {
    return std::chrono::duration_cast<SteadyDuration>(std::chrono::duration<double>(seconds));
}

}  // namespace

ServerError::ServerError(std::vector<ServerProblem> problems)
    : std::runtime_error("cannot serve: " + describeProblems(problems)),
      problems_(std::move(problems)) {}

std::vector<ServerProblem> validate(const ServerSettings& settings) {
    std::vector<ServerProblem> problems;
    auto problem = [&](ServerField field, std::string message) {
        problems.push_back({field, std::move(message), std::nullopt});
    };
    if (settings.host.empty()) problem(ServerField::Host, "is empty");
    if (settings.port < 0 || settings.port > 65535)
        problem(ServerField::Port,
                std::to_string(settings.port) + " is outside 0..65535 (0 takes a free port)");
    if (settings.window < 1 || settings.window > ServerSettings::kMaxWindow)
        problem(ServerField::Window, std::to_string(settings.window) + " is outside 1.." +
                                         std::to_string(ServerSettings::kMaxWindow));
    // Below the minimum, one packet's interval would overflow the pacing timer.
    if (settings.rate_hz &&
        (!std::isfinite(*settings.rate_hz) || *settings.rate_hz < ServerSettings::kMinRateHz ||
         *settings.rate_hz > ServerSettings::kMaxRateHz))
        problem(ServerField::Rate, shortestNumber(*settings.rate_hz) + " is outside [" +
                                       shortestNumber(ServerSettings::kMinRateHz) + ", " +
                                       shortestNumber(ServerSettings::kMaxRateHz) +
                                       "] packets per second");
    if (settings.threads < 1 || settings.threads > ServerSettings::kMaxThreads)
        problem(ServerField::Threads, std::to_string(settings.threads) + " is outside 1.." +
                                          std::to_string(ServerSettings::kMaxThreads));
    if (settings.max_clients < 1 || settings.max_clients > ServerSettings::kMaxClients)
        problem(ServerField::MaxClients, std::to_string(settings.max_clients) + " is outside 1.." +
                                             std::to_string(ServerSettings::kMaxClients));
    if (!std::isfinite(settings.ack_timeout_seconds) || settings.ack_timeout_seconds < 0.0 ||
        settings.ack_timeout_seconds > ServerSettings::kMaxAckTimeoutSeconds)
        problem(ServerField::AckTimeout, shortestNumber(settings.ack_timeout_seconds) +
                                             " is outside 0.." +
                                             shortestNumber(ServerSettings::kMaxAckTimeoutSeconds) +
                                             " seconds (0 never times out)");
    if (!(settings.coalesce_seconds >= 0.0 &&
          settings.coalesce_seconds <= ServerSettings::kMaxCoalesceSeconds))
        problem(ServerField::Coalesce,
                shortestNumber(std::clamp(settings.coalesce_seconds, -1e9, 1e9)) +
                    " is outside 0.." + shortestNumber(ServerSettings::kMaxCoalesceSeconds) +
                    " seconds (0 writes each packet at once)");
    if (settings.encoding.mode != StreamMode::Full)
        for (ServerProblem& encoding : validate(settings.encoding))
            problems.push_back(std::move(encoding));
    return problems;
}

std::string_view clientStateName(ClientState state) {
    switch (state) {
        case ClientState::Streaming:
            return "streaming";
        case ClientState::Paused:
            return "paused";
        case ClientState::Ended:
            return "ended";
        case ClientState::Stopped:
            return "stopped";
        case ClientState::Disconnected:
            return "disconnected";
    }
    return "streaming";
}

class Session;
class Refusal;

/// One I/O thread and the connections it serves. Its sessions are touched on its thread only.
struct IoWorker {
    // Declared first so that it is destroyed last: sockets and timers belong to it.
    asio::io_context io;
    /// Keeps run() going while the worker has no connection; released by stop().
    std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work{
        asio::make_work_guard(io)};
    std::thread thread;
    std::set<std::shared_ptr<Session>> sessions;  ///< this worker's thread only
    /// The thread's CPU clock (set by start()), and its total once the thread has ended.
    std::atomic<std::optional<clockid_t>> cpu_clock;
    std::atomic<double> final_cpu_seconds{-1.0};

    double cpuSeconds() const {
        const std::optional<clockid_t> clock = cpu_clock.load();
        timespec spent{};
        if (final_cpu_seconds.load() < 0.0 && clock && clock_gettime(*clock, &spent) == 0)
            return static_cast<double>(spent.tv_sec) + static_cast<double>(spent.tv_nsec) * 1e-9;
        return std::max(final_cpu_seconds.load(), 0.0);
    }
};

/// The server's state on its thread; Server::Impl is this, under the name the header declares.
class ServerCore {
  public:
    ServerCore(std::shared_ptr<FrameSource> source_in, ServerSettings settings_in,
               Server::LogSink sink_in)
        : workers(makeWorkers(settings_in.threads)),
          source(std::move(source_in)),
          settings(std::move(settings_in)),
          sink(std::move(sink_in)) {
        std::vector<ServerProblem> problems = validate(settings);
        // The extensions send timed frames: they need times, from the source or a rate.
        if (settings.encoding.mode != StreamMode::Full && !source->timed() && !settings.rate_hz)
            problems.push_back({ServerField::Mode,
                                std::string(streamModeName(settings.encoding.mode)) +
                                    " sends timed frames: " + source->origin() +
                                    " is a script, so give it a pace with {related} HZ",
                                ServerField::Rate});
        if (!problems.empty()) throw ServerError(std::move(problems));
        if (source->frameCount() == 0)
            throw ServerError("cannot serve: " + source->origin() + " has nothing to send");
        source->setWake([this] {
            for (const std::unique_ptr<IoWorker>& worker : workers)
                asio::post(worker->io, [this, w = worker.get()] { pumpAll(*w); });
        });
    }

    void start();
    void stop();
    void log(const std::string& line) {
        std::lock_guard lock(sink_mutex);
        if (sink) sink(line);
    }
    void publish(const ClientStatus& status);
    /// On `worker`'s thread: the session has closed.
    void forget(IoWorker& worker, const std::shared_ptr<Session>& session) {
        if (worker.sessions.erase(session) > 0) open_sessions.fetch_sub(1);
    }
    /// A live source may have new frames: every client of `worker` takes what its pace allows.
    void pumpAll(IoWorker& worker);

    // Declared first so that they are destroyed last: sockets and timers belong to them. The
    // acceptor and the refusals live on the first worker's thread.
    std::vector<std::unique_ptr<IoWorker>> workers;
    /// `threads` workers, kept within 1..kMaxThreads until validate() has refused a bad count.
    static std::vector<std::unique_ptr<IoWorker>> makeWorkers(int threads) {
        std::vector<std::unique_ptr<IoWorker>> made;
        for (int i = 0; i < std::clamp(threads, 1, ServerSettings::kMaxThreads); ++i)
            made.push_back(std::make_unique<IoWorker>());
        return made;
    }
    asio::io_context& accept_io() { return workers.front()->io; }
    tcp::acceptor acceptor{accept_io()};
    asio::steady_timer accept_retry{accept_io()};

    const std::shared_ptr<FrameSource> source;
    const ServerSettings settings;
    Server::SendObserver send_observer;  ///< set before start()

    /// Connections served now, over every worker: the acceptor counts up, a worker down.
    std::atomic<std::size_t> open_sessions{0};
    std::set<std::shared_ptr<Refusal>> refusals;  ///< accepting thread only: refused, lingering
    std::uint64_t next_id = 1;                    ///< accepting thread only
    std::size_t next_worker = 0;                  ///< accepting thread only: round robin

    mutable std::mutex state_mutex;  ///< guards the members below
    std::map<std::uint64_t, ClientStatus> statuses;
    std::set<std::uint64_t> closed_ids;  ///< the statuses of clients no longer connected
    std::uint16_t bound_port = 0;
    std::string bound_address;
    bool started = false;
    bool stopped = false;

  private:
    void accept();
    /// Tells a connection beyond max_clients why, then closes it.
    void refuse(tcp::socket socket);

    Server::LogSink sink;
    std::mutex sink_mutex;
};

/// One client connection. Lives on the server thread; owned by ServerCore::sessions while open and
/// by its pending handlers until they have run.
class Session : public std::enable_shared_from_this<Session> {
  public:
    /// `socket` belongs to `worker`'s io_context; the session lives on that worker's thread.
    Session(ServerCore& server, IoWorker& worker, tcp::socket socket, std::uint64_t id)
        : server_(server),
          worker_(worker),
          socket_(std::move(socket)),
          pace_timer_(worker.io),
          linger_timer_(worker.io),
          ack_timer_(worker.io),
          coalesce_timer_(worker.io) {
        status_.id = id;
        asio::error_code ec;
        const tcp::endpoint remote = socket_.remote_endpoint(ec);
        status_.address = ec ? "client " + std::to_string(id) : endpointText(remote);
    }

    void begin() {
        asio::error_code ignored;
        // Packets are a few bytes each: without this, Nagle's algorithm would hold each one back
        // until the previous acknowledgement's TCP ACK, some 40 ms on Linux.
        socket_.set_option(tcp::no_delay(true), ignored);
        server_.log(status_.address + " connected (client " + std::to_string(status_.id) + ")");
        publish();
        read();
        pump();
    }

    /// Ends the connection; `why` empty logs nothing. Idempotent.
    void close(ClientState final_state, const std::string& why) {
        if (closed_) return;
        closed_ = true;
        status_.state = final_state;
        status_.connected = false;
        if (!why.empty()) server_.log(status_.address + " " + why);
        // Published before the socket closes, so whoever sees the close finds the final state.
        publish();
        asio::error_code ignored;
        pace_timer_.cancel();
        linger_timer_.cancel();
        ack_timer_.cancel();
        coalesce_timer_.cancel();
        socket_.shutdown(tcp::socket::shutdown_both, ignored);
        socket_.close(ignored);
        server_.forget(worker_, shared_from_this());
    }

  private:
    /// "after 12 of 490 packets" (without "of" when looping).
    std::string progress() const {
        std::string text = "after " + std::to_string(status_.packets_sent);
        if (const std::optional<std::size_t> count = server_.source->frameCount();
            count && !server_.settings.loop)
            text += " of " + std::to_string(*count);
        return text + " packets";
    }

    void read() {
        socket_.async_read_some(asio::buffer(buffer_),
                                [self = shared_from_this()](asio::error_code ec, std::size_t n) {
                                    self->onRead(ec, n);
                                });
    }

    void onRead(asio::error_code ec, std::size_t bytes) {
        if (closed_) return;
        events_.clear();
        if (ec) {
            assembler_.finish(events_);
            for (const WireEvent& event : events_) handle(event);
            if (closed_) return;
            if (ec == asio::error::eof && ended_)
                close(ClientState::Ended, "");
            else if (ec == asio::error::eof)
                close(ClientState::Disconnected, "disconnected " + progress());
            else
                close(ClientState::Disconnected,
                      "connection lost " + progress() + ": " + ec.message());
            return;
        }
        assembler_.feed(std::string_view(buffer_.data(), bytes), events_);
        for (const WireEvent& event : events_) {
            handle(event);
            if (closed_) return;
        }
        read();
        pump();
    }

    void handle(const WireEvent& event) {
        if (event.kind == WireEvent::Kind::Error) {
            reportError(event.reason + "; ignored");
            publish();
            return;
        }
        if (event.kind == WireEvent::Kind::Extension) {
            negotiate(event.extension);
            publish();
            return;
        }
        switch (event.code) {
            case ControlCode::Ack:
                if (status_.in_flight == 0) {
                    reportError("acknowledgement with no packet outstanding; ignored");
                } else {
                    --status_.in_flight;
                    ++status_.packets_acknowledged;
                    waiting_since_.reset();  // progress: the acknowledgement timeout starts over
                }
                break;
            case ControlCode::Pause:
                if (!paused_) {
                    paused_ = true;
                    if (!ended_) status_.state = ClientState::Paused;
                    server_.log(status_.address + " paused " + progress());
                }
                break;
            case ControlCode::Resume:
                if (paused_) {
                    paused_ = false;
                    waiting_since_.reset();
                    if (!ended_) status_.state = ClientState::Streaming;
                    server_.log(status_.address + " resumed " + progress());
                }
                break;
            case ControlCode::Stop:
                close(ClientState::Stopped, "stopped by the client " + progress());
                return;
            case ControlCode::EndOfTransmission:
                break;  // the assembler never yields it from a client
        }
        publish();
    }

    /// A hello (the assembler yields only hellos from clients): grants the server's extension
    /// mode if the client offers it, from the next frame on, and answers with an accept. Paper
    /// packets already sent stay as they were: the encoder starts from the last of them.
    void negotiate(const ExtensionPacket& hello) {
        if (hello_seen_ || ended_) {
            reportError(ended_ ? "a hello after the end of transmission; ignored"
                               : "a second hello; ignored");
            return;
        }
        hello_seen_ = true;
        const EncoderSettings& encoding = server_.settings.encoding;
        const bool granted =
            encoding.mode != StreamMode::Full &&
            std::find(hello.modes.begin(), hello.modes.end(), encoding.mode) != hello.modes.end();
        if (!granted) {
            send(acceptPacket(StreamMode::Full, std::nullopt));
            server_.log(status_.address + " offered " + offered(hello) + "; sending " +
                        (encoding.mode == StreamMode::Full
                             ? std::string("the paper's packets")
                             : "the paper's packets (this server sends only " +
                                   std::string(streamModeName(encoding.mode)) + ")"));
            return;
        }
        // The player holds the last paper packet sent.
        std::vector<facs::AuActivation> holds;
        std::optional<double> base;
        if (last_sent_) {
            for (const facs::AuActivation& unit : last_sent_->aus)
                if (unit.intensity > 0.0f) holds.push_back(unit);
            base = last_sent_->seconds;
        }
        encoder_ = makeEncoder(encoding);
        encoder_->start(holds, base);
        status_.mode = encoding.mode;
        send(acceptPacket(encoding.mode, base));
        server_.log(status_.address + " offered " + offered(hello) + "; sending " +
                    std::string(streamModeName(encoding.mode)) + " after " +
                    std::to_string(status_.packets_sent) + " paper packet" +
                    (status_.packets_sent == 1 ? "" : "s"));
    }

    static std::string offered(const ExtensionPacket& hello) {
        // Appended piece by piece: GCC 12 at -O3 reports a false -Wstringop-overflow on a
        // character string put in front of a temporary std::string.
        std::string text = "{";
        for (StreamMode mode : hello.modes) {
            if (text.size() > 1) text += ',';
            text += streamModeName(mode);
        }
        for (const std::string& name : hello.unknown) {
            if (text.size() > 1) text += ',';
            text += name;
        }
        text += '}';
        return text;
    }

    /// A frame's time for pacing and the extensions: with a rate, its index in the pass over the
    /// rate; else the source's own time. Later passes (--loop) continue the clock.
    double sourceSeconds(const SourceFrame& frame) const {
        const double in_pass = server_.settings.rate_hz ? static_cast<double>(status_.position) /
                                                              *server_.settings.rate_hz
                                                        : frame.seconds;
        return in_pass + static_cast<double>(status_.passes) * pass_seconds_;
    }

    /// The wait before the next frame after `previous` (nullopt: the first of the stream): 0
    /// sends it as soon as flow control allows.
    double intervalBefore(const std::optional<double>& previous, double seconds) const {
        if (server_.settings.rate_hz) return 1.0 / *server_.settings.rate_hz;
        if (!server_.source->timed()) return 0.0;
        if (!previous) return kFallbackFrameSeconds;  // paced from here on
        return seconds - *previous;
    }

    /// The source time one pass takes, for --loop: from its first frame to its last, plus the
    /// gap before the first again (one frame at the mean interval, or at the rate).
    double passSeconds() const {
        if (!pass_first_) return 0.0;
        const double span = pass_last_ - *pass_first_;
        if (server_.settings.rate_hz) return span + 1.0 / *server_.settings.rate_hz;
        if (!server_.source->timed()) return 0.0;
        const double gap = status_.position > 1 && span > 0
                               ? span / static_cast<double>(status_.position - 1)
                               : kFallbackFrameSeconds;
        return span + gap;
    }

    /// The frame the cursor gave that has not been sent yet, with its time.
    struct NextFrame {
        SourceFrame frame;
        double seconds{0.0};
        double interval{0.0};
    };
    /// A paper packet as sent: what the player holds, for a hello that comes later.
    struct SentFrame {
        std::vector<facs::AuActivation> aus;
        double seconds{0.0};
    };

    /// Takes the next frame from the cursor into next_ (opening a new pass with --loop); false
    /// when there is none yet (a live source) or the source has ended for this client.
    bool takeFrame() {
        if (next_) return true;
        if (source_ended_) return false;
        if (!cursor_) cursor_ = server_.source->open();
        SourceFrame frame;
        switch (cursor_->next(frame)) {
            case FrameCursor::Status::NotYet:
                return false;
            case FrameCursor::Status::End:
                if (!server_.settings.loop || status_.position == 0) {
                    source_ended_ = true;
                    return false;
                }
                // Another pass: the clock goes on from the end of this one. Every pass of a
                // recording takes the same time.
                if (status_.passes == 0) pass_seconds_ = passSeconds();
                pass_first_.reset();
                status_.position = 0;
                ++status_.passes;
                cursor_ = server_.source->open();
                return takeFrame();
            case FrameCursor::Status::Frame:
                break;
        }
        NextFrame next;
        next.seconds = sourceSeconds(frame);
        const double pass_start = static_cast<double>(status_.passes) * pass_seconds_;
        if (status_.position == 0 && previous_seconds_)
            next.interval = next.seconds - *previous_seconds_;  // the gap passSeconds() allowed
        else
            next.interval = intervalBefore(previous_seconds_, next.seconds);
        if (status_.position == 0) pass_first_ = next.seconds - pass_start;
        pass_last_ = next.seconds - pass_start;
        previous_seconds_ = next.seconds;
        ++status_.position;
        next.frame = std::move(frame);
        next_ = std::move(next);
        return true;
    }

    /// The AU set of a frame for an encoder or a later hello; nullopt (logged) for a packet that
    /// is not one.
    std::optional<std::vector<facs::AuActivation>> ausOf(const SourceFrame& frame) {
        try {
            return facs::parseExpression(frame.packet).units;
        } catch (const facs::NotationError& error) {
            server_.log(server_.source->origin() + ":" + std::to_string(frame.line) + ": packet '" +
                        frame.packet + "' is not an AU set: " + error.reason() + "; skipped");
            return std::nullopt;
        }
    }

    /// Sends one data packet: counted against the window, numbered for the send observer.
    void sendData(std::string packet) {
        ++status_.in_flight;
        ++status_.packets_sent;
        if (server_.send_observer)
            server_.send_observer(status_.id, status_.packets_sent,
                                  std::chrono::steady_clock::now());
        send(std::move(packet));
    }

  public:
    /// Sends what flow control and pacing allow now; arms the pace timer for the rest. A live
    /// source with nothing new leaves it to the source's wake to call again.
    void pump() {
        if (closed_ || ended_) return;
        const auto window = static_cast<std::size_t>(server_.settings.window);
        while (!paused_ && status_.in_flight < window) {
            if (!encoded_.empty()) {
                sendData(std::move(encoded_.front()));
                encoded_.erase(encoded_.begin());
                continue;
            }
            if (!takeFrame()) {
                if (!source_ended_) break;  // a live source: nothing yet
                if (encoder_ && !encoder_finished_) {
                    encoder_finished_ = true;
                    encoder_->finish(encoded_);
                    continue;
                }
                if (status_.in_flight == 0) {
                    ++status_.passes;
                    ended_ = true;
                    status_.state = ClientState::Ended;
                    send(std::string(controlPacket(ControlCode::EndOfTransmission)));
                    server_.log(status_.address + " end of transmission after " +
                                std::to_string(status_.packets_sent) + " packets");
                }
                break;
            }
            if (const double interval = next_->interval; interval > 0.0) {
                const SteadyTime now = std::chrono::steady_clock::now();
                const auto step = std::chrono::duration_cast<SteadyDuration>(
                    std::chrono::duration<double>(interval));
                SteadyTime due = last_due_ ? *last_due_ + step : now;
                // Held back by flow control for more than a frame: go on at the source's pace
                // from now instead of bursting to catch up.
                if (now - due > step) due = now;
                if (due > now) {
                    armPaceTimer(due);
                    break;
                }
                last_due_ = due;
            }
            NextFrame next = std::move(*next_);
            next_.reset();
            if (encoder_) {
                if (const auto aus = ausOf(next.frame))
                    encoder_->push(next.seconds, *aus, encoded_);
                continue;
            }
            // Kept only while a hello may still come and ask for an extension.
            if (!hello_seen_ && server_.settings.encoding.mode != StreamMode::Full)
                if (auto aus = ausOf(next.frame))
                    last_sent_ = SentFrame{std::move(*aus), next.seconds};
            sendData(std::move(next.frame.packet));
        }
        watchAcknowledgements();
        publish();
    }

  private:
    /// Counts bad input from the client and logs it, up to kMaxLoggedErrorsPerClient lines.
    void reportError(const std::string& what) {
        ++status_.errors;
        if (status_.errors <= ServerSettings::kMaxLoggedErrorsPerClient)
            server_.log(status_.address + ": " + what);
        else if (status_.errors == ServerSettings::kMaxLoggedErrorsPerClient + 1)
            server_.log(status_.address +
                        ": further errors from this client are counted, not logged");
    }

    /// While the client owes an acknowledgement and has not paused, runs the acknowledgement
    /// timeout from the moment it began to owe one (or from its last acknowledgement).
    void watchAcknowledgements() {
        if (server_.settings.ack_timeout_seconds <= 0.0) return;
        if (paused_ || status_.in_flight == 0) {
            waiting_since_.reset();
            return;
        }
        if (!waiting_since_) waiting_since_ = std::chrono::steady_clock::now();
        if (ack_timer_armed_) return;  // it re-arms itself for the latest waiting_since_
        ack_timer_armed_ = true;
        ack_timer_.expires_at(*waiting_since_ +
                              secondsToDuration(server_.settings.ack_timeout_seconds));
        ack_timer_.async_wait([self = shared_from_this()](asio::error_code ec) {
            self->ack_timer_armed_ = false;
            if (!ec && !self->closed_) self->onAckTimeout();
        });
    }

    void onAckTimeout() {
        if (!waiting_since_ || paused_ || status_.in_flight == 0) return;
        const double timeout = server_.settings.ack_timeout_seconds;
        if (std::chrono::steady_clock::now() < *waiting_since_ + secondsToDuration(timeout)) {
            watchAcknowledgements();  // an acknowledgement came meanwhile: wait from it
            return;
        }
        close(ClientState::Disconnected, "no acknowledgement for " + shortestNumber(timeout) +
                                             " s while not paused (--ack-timeout); "
                                             "closing the connection " +
                                             progress());
    }

    void armPaceTimer(SteadyTime due) {
        if (pace_timer_armed_) return;
        pace_timer_armed_ = true;
        pace_timer_.expires_at(due);
        pace_timer_.async_wait([self = shared_from_this()](asio::error_code ec) {
            self->pace_timer_armed_ = false;
            if (!ec) self->pump();
        });
    }

    void send(std::string bytes) {
        status_.bytes_sent += bytes.size();
        outgoing_.push_back(std::move(bytes));
        write();
    }

    void write() {
        if (writing_ || outgoing_.empty() || closed_) return;
        if (server_.settings.coalesce_seconds > 0.0) {
            // Hold what is queued for the budget from the first of it, then write it all at once.
            if (!coalesce_due_) {
                coalesce_due_ = std::chrono::steady_clock::now() +
                                secondsToDuration(server_.settings.coalesce_seconds);
                coalesce_timer_.expires_at(*coalesce_due_);
                coalesce_timer_.async_wait([self = shared_from_this()](asio::error_code ec) {
                    if (ec || self->closed_) return;
                    self->coalesce_ready_ = true;
                    self->write();
                });
            }
            if (!coalesce_ready_) return;
            coalesce_due_.reset();
            coalesce_ready_ = false;
            std::string together;
            for (const std::string& bytes : outgoing_) together += bytes;
            outgoing_.clear();
            outgoing_.push_back(std::move(together));
        }
        writing_ = true;
        asio::async_write(
            socket_, asio::buffer(outgoing_.front()),
            [self = shared_from_this()](asio::error_code ec, std::size_t) { self->onWritten(ec); });
    }

    void onWritten(asio::error_code ec) {
        writing_ = false;
        if (closed_) return;
        if (ec) {
            close(ClientState::Disconnected, "connection lost " + progress() + ": " + ec.message());
            return;
        }
        outgoing_.pop_front();
        if (!outgoing_.empty()) {
            write();
            return;
        }
        if (ended_) {
            // Everything is said. Half-close and let the client close, so that its last bytes
            // are read rather than answered with a reset that could destroy the {-2} in flight.
            asio::error_code ignored;
            socket_.shutdown(tcp::socket::shutdown_send, ignored);
            linger_timer_.expires_after(kLingerAfterEnd);
            linger_timer_.async_wait([self = shared_from_this()](asio::error_code wait_ec) {
                if (!wait_ec) self->close(ClientState::Ended, "");
            });
        }
    }

    void publish() { server_.publish(status_); }

    ServerCore& server_;
    IoWorker& worker_;
    tcp::socket socket_;
    asio::steady_timer pace_timer_;
    asio::steady_timer linger_timer_;
    asio::steady_timer ack_timer_;
    asio::steady_timer coalesce_timer_;
    std::optional<SteadyTime> coalesce_due_;   ///< queued packets are written together then
    bool coalesce_ready_ = false;              ///< the budget has run out: write now
    std::optional<SteadyTime> waiting_since_;  ///< owes an acknowledgement since then
    PacketAssembler assembler_{Sender::Client};
    std::array<char, 512> buffer_{};
    std::vector<WireEvent> events_;
    std::deque<std::string> outgoing_;  ///< at most `window` packets and {-2}
    ClientStatus status_;
    std::optional<SteadyTime> last_due_;
    std::unique_ptr<FrameCursor> cursor_;     ///< this client's place in the source
    std::optional<NextFrame> next_;           ///< taken from the cursor, not yet sent
    std::optional<double> previous_seconds_;  ///< time of the frame before next_
    std::optional<double> pass_first_;        ///< time of this pass's first frame, in the pass
    double pass_last_ = 0.0;                  ///< time of its latest frame, in the pass
    double pass_seconds_ = 0.0;               ///< source time of one pass, once the first ended
    std::optional<SentFrame> last_sent_;      ///< the latest paper packet, for a hello
    bool source_ended_ = false;
    std::unique_ptr<StreamEncoder> encoder_;  ///< after a granted hello
    std::vector<std::string> encoded_;        ///< packets the encoder owes, not yet sent
    bool hello_seen_ = false;
    bool encoder_finished_ = false;
    bool writing_ = false;
    bool paused_ = false;
    bool ended_ = false;  ///< {-2} queued
    bool closed_ = false;
    bool pace_timer_armed_ = false;
    bool ack_timer_armed_ = false;
};

/// A connection beyond ServerSettings::max_clients: it is sent one line saying why, then closed
/// once the client has read it (or after kRefusalLinger). Reading until the client closes avoids
/// answering unread bytes (a hello) with a reset, which could destroy the line in flight.
class Refusal : public std::enable_shared_from_this<Refusal> {
  public:
    Refusal(ServerCore& server, tcp::socket socket, std::string line)
        : server_(server),
          socket_(std::move(socket)),
          timer_(server.accept_io()),
          line_(std::move(line)) {}

    void begin() {
        asio::async_write(socket_, asio::buffer(line_),
                          [self = shared_from_this()](asio::error_code ec, std::size_t) {
                              if (ec) {
                                  self->close();
                                  return;
                              }
                              asio::error_code ignored;
                              self->socket_.shutdown(tcp::socket::shutdown_send, ignored);
                              self->drain();
                          });
        timer_.expires_after(kRefusalLinger);
        timer_.async_wait([self = shared_from_this()](asio::error_code ec) {
            if (!ec) self->close();
        });
    }

    void close() {
        if (closed_) return;
        closed_ = true;
        asio::error_code ignored;
        timer_.cancel();
        socket_.close(ignored);
        server_.refusals.erase(shared_from_this());
    }

  private:
    void drain() {
        socket_.async_read_some(asio::buffer(scratch_),
                                [self = shared_from_this()](asio::error_code ec, std::size_t) {
                                    if (ec || self->closed_)
                                        self->close();
                                    else
                                        self->drain();
                                });
    }

    ServerCore& server_;
    tcp::socket socket_;
    asio::steady_timer timer_;
    std::string line_;
    std::array<char, 256> scratch_{};
    bool closed_ = false;
};

class Server::Impl : public ServerCore {
  public:
    using ServerCore::ServerCore;
};

void ServerCore::pumpAll(IoWorker& worker) {
    const std::set<std::shared_ptr<Session>> open = worker.sessions;
    for (const std::shared_ptr<Session>& session : open) session->pump();
}

void ServerCore::publish(const ClientStatus& status) {
    std::lock_guard lock(state_mutex);
    statuses[status.id] = status;
    // Called for every packet and acknowledgement: constant work per call, whatever the number
    // of clients (a scan of every status here took most of the server's time at 1000 clients).
    if (!status.connected) closed_ids.insert(status.id);
    // Ids grow with time, so the first closed entries are the oldest.
    while (closed_ids.size() > kFinishedClientsKept) {
        statuses.erase(*closed_ids.begin());
        closed_ids.erase(closed_ids.begin());
    }
}

void ServerCore::start() {
    {
        std::lock_guard lock(state_mutex);
        if (started) throw ServerError("the server was already started");
        started = true;
    }
    const std::string wanted = formatHostPort(settings.host, settings.port);
    asio::error_code ec;
    tcp::resolver resolver(accept_io());
    const auto results =
        resolver.resolve(settings.host, std::to_string(settings.port),
                         tcp::resolver::passive | tcp::resolver::numeric_service, ec);
    if (ec || results.empty())
        throw ServerError("cannot listen on " + wanted + ": cannot resolve '" + settings.host +
                          "': " + (ec ? ec.message() : "no address"));
    const tcp::endpoint endpoint = results.begin()->endpoint();
    auto fail = [&](const char* step) {
        asio::error_code ignored;
        acceptor.close(ignored);
        throw ServerError("cannot listen on " + wanted + ": " + step + ": " + ec.message());
    };
    if (acceptor.open(endpoint.protocol(), ec)) fail("open");
    if (acceptor.set_option(tcp::acceptor::reuse_address(true), ec)) fail("set SO_REUSEADDR");
    if (acceptor.bind(endpoint, ec)) fail("bind");
    if (acceptor.listen(asio::socket_base::max_listen_connections, ec)) fail("listen");
    const tcp::endpoint local = acceptor.local_endpoint(ec);
    {
        std::lock_guard lock(state_mutex);
        bound_port = local.port();
        bound_address = endpointText(local);
    }
    log("listening on " + endpointText(local));
    accept();
    for (const std::unique_ptr<IoWorker>& worker : workers) {
        IoWorker& w = *worker;
        w.thread = std::thread([this, &w] {
            // A handler that throws is a bug; keep serving the other clients rather than dying.
            while (true) {
                try {
                    w.io.run();
                    break;
                } catch (const std::exception& error) {
                    log(std::string("internal error in a server thread: ") + error.what());
                }
            }
            timespec spent{};
            if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &spent) == 0)
                w.final_cpu_seconds.store(static_cast<double>(spent.tv_sec) +
                                          static_cast<double>(spent.tv_nsec) * 1e-9);
        });
        clockid_t clock = 0;
        if (pthread_getcpuclockid(w.thread.native_handle(), &clock) == 0) w.cpu_clock = clock;
    }
}

void ServerCore::accept() {
    // Each connection is accepted straight onto the io_context of the worker whose turn it is.
    IoWorker& worker = *workers[next_worker];
    acceptor.async_accept(worker.io, [this, &worker](asio::error_code ec, tcp::socket socket) {
        if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;
        if (ec) {
            // Typically out of file descriptors: wait a little rather than spin.
            log("cannot accept a connection: " + ec.message());
            accept_retry.expires_after(std::chrono::milliseconds(100));
            accept_retry.async_wait([this](asio::error_code wait_ec) {
                if (!wait_ec) accept();
            });
            return;
        }
        if (open_sessions.load() >= static_cast<std::size_t>(settings.max_clients)) {
            refuse(std::move(socket));
            accept();
            return;
        }
        next_worker = (next_worker + 1) % workers.size();
        open_sessions.fetch_add(1);
        auto session = std::make_shared<Session>(*this, worker, std::move(socket), next_id++);
        asio::post(worker.io, [session, &worker] {
            worker.sessions.insert(session);
            session->begin();
        });
        accept();
    });
}

void ServerCore::refuse(tcp::socket socket) {
    asio::error_code ec;
    const tcp::endpoint remote = socket.remote_endpoint(ec);
    const std::string limit = std::to_string(settings.max_clients);
    const std::string full =
        std::to_string(open_sessions.load()) + " of " + limit + " clients connected";
    log((ec ? std::string("a client") : endpointText(remote)) + " refused: " + full +
        " (--max-clients " + limit + ")");
    if (refusals.size() >= kMaxLingeringRefusals) {
        socket.close(ec);  // a flood of connections: no time for words
        return;
    }
    auto refusal = std::make_shared<Refusal>(*this, std::move(socket),
                                             "server full: " + full + "; try again later\n");
    refusals.insert(refusal);
    refusal->begin();
}

void ServerCore::stop() {
    {
        std::lock_guard lock(state_mutex);
        if (!started || stopped) return;
        stopped = true;
    }
    asio::post(accept_io(), [this] {
        asio::error_code ignored;
        acceptor.close(ignored);
        accept_retry.cancel();
        const std::set<std::shared_ptr<Refusal>> refused = refusals;
        for (const std::shared_ptr<Refusal>& refusal : refused) refusal->close();
        // Posted from the accepting thread after the acceptor closed, so they come after every
        // connection it handed to a worker: each is closed.
        for (const std::unique_ptr<IoWorker>& worker : workers) {
            asio::post(worker->io, [w = worker.get()] {
                const std::set<std::shared_ptr<Session>> open = w->sessions;
                for (const std::shared_ptr<Session>& session : open)
                    session->close(ClientState::Disconnected,
                                   "disconnected: the server is stopping");
            });
            worker->work.reset();
        }
    });
    if (!workers.front()->thread.joinable()) return;  // start() failed: nothing ever ran
    for (const std::unique_ptr<IoWorker>& worker : workers) worker->thread.join();
    log("server stopped");
}

Server::Server(std::shared_ptr<FrameSource> source, ServerSettings settings, LogSink sink)
    : impl_(std::make_unique<Impl>(std::move(source), std::move(settings), std::move(sink))) {}

Server::Server(StreamSource source, ServerSettings settings, LogSink sink)
    : Server(std::make_shared<RecordedSource>(std::move(source)), std::move(settings),
             std::move(sink)) {}

Server::~Server() {
    stop();
    impl_->source->setWake({});  // a live source must not wake a server that is gone
}

void Server::start() {
    impl_->start();
}

void Server::stop() {
    impl_->stop();
}

bool Server::running() const {
    std::lock_guard lock(impl_->state_mutex);
    return impl_->started && !impl_->stopped;
}

std::uint16_t Server::port() const {
    std::lock_guard lock(impl_->state_mutex);
    return impl_->bound_port;
}

std::string Server::address() const {
    std::lock_guard lock(impl_->state_mutex);
    return impl_->bound_address;
}

const FrameSource& Server::source() const {
    return *impl_->source;
}

double Server::threadCpuSeconds() const {
    double total = 0.0;
    for (const std::unique_ptr<IoWorker>& worker : impl_->workers) total += worker->cpuSeconds();
    return total;
}

void Server::setSendObserver(SendObserver observer) {
    std::lock_guard lock(impl_->state_mutex);
    if (impl_->started) throw ServerError("setSendObserver() after start()");
    impl_->send_observer = std::move(observer);
}

std::vector<ClientStatus> Server::clients() const {
    std::lock_guard lock(impl_->state_mutex);
    std::vector<ClientStatus> result;
    result.reserve(impl_->statuses.size());
    for (const auto& [id, status] : impl_->statuses) result.push_back(status);
    return result;
}

}  // namespace facsimile::stream
