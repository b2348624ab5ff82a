#include "stream/server.hpp"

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
#include <pthread.h>
#include <set>
#include <thread>
#include <time.h>

#include "facs/notation.hpp"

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

/// The shortest text that reads back as `value`: "0.5", "60", "1e-300".
std::string shortestText(double value) {
    std::array<char, 32> buffer{};
    const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
    return error == std::errc() ? std::string(buffer.data(), end) : std::to_string(value);
}

SteadyDuration secondsToDuration(double seconds) {
    return std::chrono::duration_cast<SteadyDuration>(std::chrono::duration<double>(seconds));
}

}  // namespace

std::vector<std::string> validate(const ServerSettings& settings) {
    std::vector<std::string> problems;
    if (settings.host.empty()) problems.push_back("--host is empty");
    if (settings.port < 0 || settings.port > 65535)
        problems.push_back("--port " + std::to_string(settings.port) +
                           " is outside 0..65535 (0 takes a free port)");
    if (settings.window < 1 || settings.window > ServerSettings::kMaxWindow)
        problems.push_back("--window " + std::to_string(settings.window) + " is outside 1.." +
                           std::to_string(ServerSettings::kMaxWindow));
    // Below the minimum, one packet's interval would overflow the pacing timer.
    if (settings.rate_hz && (!std::isfinite(*settings.rate_hz) ||
                             *settings.rate_hz < ServerSettings::kMinRateHz ||
                             *settings.rate_hz > ServerSettings::kMaxRateHz))
        problems.push_back("--rate " + shortestText(*settings.rate_hz) + " is outside [" +
                           shortestText(ServerSettings::kMinRateHz) + ", " +
                           shortestText(ServerSettings::kMaxRateHz) + "] packets per second");
    if (settings.max_clients < 1 || settings.max_clients > ServerSettings::kMaxClients)
        problems.push_back("--max-clients " + std::to_string(settings.max_clients) +
                           " is outside 1.." + std::to_string(ServerSettings::kMaxClients));
    if (!std::isfinite(settings.ack_timeout_seconds) || settings.ack_timeout_seconds < 0.0 ||
        settings.ack_timeout_seconds > ServerSettings::kMaxAckTimeoutSeconds)
        problems.push_back("--ack-timeout " + shortestText(settings.ack_timeout_seconds) +
                           " is outside 0.." + shortestText(ServerSettings::kMaxAckTimeoutSeconds) +
                           " seconds (0 never times out)");
    if (settings.encoding.mode != StreamMode::Full)
        for (std::string& problem : validate(settings.encoding)) problems.push_back(problem);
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

/// The server's state on its thread; Server::Impl is this, under the name the header declares.
class ServerCore {
  public:
    ServerCore(StreamSource source_in, ServerSettings settings_in, Server::LogSink sink_in)
        : source(std::move(source_in)), settings(std::move(settings_in)), sink(std::move(sink_in)) {
        std::vector<std::string> problems = validate(settings);
        if (source.frames.empty()) problems.push_back(source.origin + " has nothing to send");
        if (!problems.empty()) {
            std::string message = "cannot serve: ";
            for (std::size_t i = 0; i < problems.size(); ++i)
                message += (i ? "; " : "") + problems[i];
            throw ServerError(message);
        }
        intervals = frameIntervals();
        if (settings.encoding.mode != StreamMode::Full) prepareEncoding();
    }

    void start();
    void stop();
    void log(const std::string& line) {
        std::lock_guard lock(sink_mutex);
        if (sink) sink(line);
    }
    void publish(const ClientStatus& status);
    void forget(const std::shared_ptr<Session>& session) { sessions.erase(session); }

    /// Seconds to wait before sending frame `index`; 0 sends as soon as flow control allows.
    double intervalBefore(std::size_t index) const { return intervals[index]; }

    // Declared first so that it is destroyed last: sockets and timers below belong to it.
    asio::io_context io;
    tcp::acceptor acceptor{io};
    asio::steady_timer accept_retry{io};
    std::thread thread;

    const StreamSource source;
    const ServerSettings settings;
    std::vector<double> intervals;
    /// Extensions only: the source as AU intensities with each frame's time, and the time one
    /// pass takes (for --loop, whose later passes continue the clock).
    std::optional<AuTrack> track;
    double pass_seconds = 0.0;
    Server::SendObserver send_observer;  ///< set before start()
    /// The server thread's CPU clock (set by start()), and its total once the thread has ended.
    std::atomic<std::optional<clockid_t>> cpu_clock;
    std::atomic<double> final_cpu_seconds{-1.0};

    std::set<std::shared_ptr<Session>> sessions;  ///< server thread only
    std::set<std::shared_ptr<Refusal>> refusals;  ///< server thread only: refused, lingering
    std::uint64_t next_id = 1;                    ///< server thread only

    mutable std::mutex state_mutex;  ///< guards the members below
    std::map<std::uint64_t, ClientStatus> statuses;
    std::set<std::uint64_t> closed_ids;  ///< the statuses of clients no longer connected
    std::uint16_t bound_port = 0;
    std::string bound_address;
    bool started = false;
    bool stopped = false;

  private:
    std::vector<double> frameIntervals() const;
    void prepareEncoding();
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
    Session(ServerCore& server, tcp::socket socket, std::uint64_t id)
        : server_(server),
          socket_(std::move(socket)),
          pace_timer_(server.io),
          linger_timer_(server.io),
          ack_timer_(server.io) {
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
        asio::error_code ignored;
        pace_timer_.cancel();
        linger_timer_.cancel();
        ack_timer_.cancel();
        socket_.shutdown(tcp::socket::shutdown_both, ignored);
        socket_.close(ignored);
        publish();
        server_.forget(shared_from_this());
    }

  private:
    /// "after 12 of 490 packets" (without "of" when looping).
    std::string progress() const {
        std::string text = "after " + std::to_string(status_.packets_sent);
        if (!server_.settings.loop) text += " of " + std::to_string(server_.source.frames.size());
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
        const bool granted = encoding.mode != StreamMode::Full &&
                             std::find(hello.modes.begin(), hello.modes.end(), encoding.mode) !=
                                 hello.modes.end();
        if (!granted) {
            send(acceptPacket(StreamMode::Full, std::nullopt));
            server_.log(status_.address + " offered " + offered(hello) + "; sending " +
                        (encoding.mode == StreamMode::Full
                             ? std::string("the paper's packets")
                             : "the paper's packets (this server sends only " +
                                   std::string(streamModeName(encoding.mode)) + ")"));
            return;
        }
        const AuTrack& track = *server_.track;
        std::vector<facs::AuActivation> holds;
        std::optional<double> base;
        if (status_.packets_sent > 0) {
            // The player holds the last paper packet sent, the frame before `position`.
            const std::size_t count = track.frameCount();
            const std::size_t last = (status_.position + count - 1) % count;
            for (std::size_t c = 0; c < track.channels.size(); ++c)
                if (track.values[last][c] > 0.0f)
                    holds.push_back({track.channels[c].au, track.values[last][c],
                                     track.channels[c].side});
            base = sourceSeconds(last) - (status_.position == 0 ? server_.pass_seconds : 0.0);
        }
        encoder_ = makeEncoder(encoding, track.channels);
        encoder_->start(holds, base);
        status_.mode = encoding.mode;
        send(acceptPacket(encoding.mode, base));
        server_.log(status_.address + " offered " + offered(hello) + "; sending " +
                    std::string(streamModeName(encoding.mode)) + " after " +
                    std::to_string(status_.packets_sent) + " paper packet" +
                    (status_.packets_sent == 1 ? "" : "s"));
    }

    static std::string offered(const ExtensionPacket& hello) {
        std::string text;
        for (StreamMode mode : hello.modes)
            text += (text.empty() ? "" : ",") + std::string(streamModeName(mode));
        for (const std::string& name : hello.unknown) text += (text.empty() ? "" : ",") + name;
        return "{" + text + "}";
    }

    /// Source time of frame `index` in the current pass: --loop keeps the clock going.
    double sourceSeconds(std::size_t index) const {
        return server_.track->seconds[index] +
               static_cast<double>(status_.passes) * server_.pass_seconds;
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

    /// Sends what flow control and pacing allow now; arms the pace timer for the rest.
    void pump() {
        if (closed_ || ended_) return;
        const std::vector<SourceFrame>& frames = server_.source.frames;
        const auto window = static_cast<std::size_t>(server_.settings.window);
        while (!paused_ && status_.in_flight < window) {
            if (!encoded_.empty()) {
                sendData(std::move(encoded_.front()));
                encoded_.erase(encoded_.begin());
                continue;
            }
            if (status_.position >= frames.size()) {
                if (encoder_ && !server_.settings.loop && !encoder_finished_) {
                    encoder_finished_ = true;
                    encoder_->finish(encoded_);
                    continue;
                }
                if (server_.settings.loop) {
                    status_.position = 0;
                    ++status_.passes;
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
            const double interval = server_.intervalBefore(status_.position);
            if (interval > 0.0) {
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
            if (encoder_) {
                encoder_->push(sourceSeconds(status_.position),
                               server_.track->values[status_.position], encoded_);
                ++status_.position;
                continue;
            }
            sendData(frames[status_.position].packet);
            ++status_.position;
        }
        watchAcknowledgements();
        publish();
    }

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
        close(ClientState::Disconnected,
              "no acknowledgement for " + shortestText(timeout) + " s while not paused (--ack-timeout); "
              "closing the connection " + progress());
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
    tcp::socket socket_;
    asio::steady_timer pace_timer_;
    asio::steady_timer linger_timer_;
    asio::steady_timer ack_timer_;
    std::optional<SteadyTime> waiting_since_;  ///< owes an acknowledgement since then
    PacketAssembler assembler_{Sender::Client};
    std::array<char, 512> buffer_{};
    std::vector<WireEvent> events_;
    std::deque<std::string> outgoing_;  ///< at most `window` packets and {-2}
    ClientStatus status_;
    std::optional<SteadyTime> last_due_;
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
        : server_(server), socket_(std::move(socket)), timer_(server.io), line_(std::move(line)) {}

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

void ServerCore::prepareEncoding() {
    const std::string mode(streamModeName(settings.encoding.mode));
    if (!source.timed && !settings.rate_hz)
        throw ServerError("cannot serve: --mode " + mode + " sends timed frames: " +
                          source.origin + " is a script, so give it a pace with --rate HZ");
    try {
        track = trackOf(source, frameTimes(source, settings.rate_hz));
    } catch (const SourceError& error) {
        throw ServerError(std::string("cannot serve: ") + error.what());
    }
    pass_seconds = track->seconds.back() - track->seconds.front() + intervals[0];
}

std::vector<double> ServerCore::frameIntervals() const {
    const std::size_t count = source.frames.size();
    std::vector<double> result(count, 0.0);
    if (settings.rate_hz) {
        result.assign(count, 1.0 / *settings.rate_hz);
    } else if (source.timed) {
        for (std::size_t i = 1; i < count; ++i)
            result[i] = source.frames[i].seconds - source.frames[i - 1].seconds;
        // Between the last frame and the first of the next pass (only with --loop).
        result[0] = count > 1 && source.durationSeconds() > 0
                        ? source.durationSeconds() / static_cast<double>(count - 1)
                        : kFallbackFrameSeconds;
    }
    return result;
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
    tcp::resolver resolver(io);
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
    thread = std::thread([this] {
        // A handler that throws is a bug; keep serving the other clients rather than dying.
        while (true) {
            try {
                io.run();
                break;
            } catch (const std::exception& error) {
                log(std::string("internal error in the server thread: ") + error.what());
            }
        }
        timespec spent{};
        if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &spent) == 0)
            final_cpu_seconds.store(static_cast<double>(spent.tv_sec) +
                                    static_cast<double>(spent.tv_nsec) * 1e-9);
    });
    clockid_t clock = 0;
    if (pthread_getcpuclockid(thread.native_handle(), &clock) == 0) cpu_clock = clock;
}

void ServerCore::accept() {
    acceptor.async_accept([this](asio::error_code ec, tcp::socket socket) {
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
        if (sessions.size() >= static_cast<std::size_t>(settings.max_clients)) {
            refuse(std::move(socket));
            accept();
            return;
        }
        auto session = std::make_shared<Session>(*this, std::move(socket), next_id++);
        sessions.insert(session);
        session->begin();
        accept();
    });
}

void ServerCore::refuse(tcp::socket socket) {
    asio::error_code ec;
    const tcp::endpoint remote = socket.remote_endpoint(ec);
    const std::string limit = std::to_string(settings.max_clients);
    const std::string full = std::to_string(sessions.size()) + " of " + limit + " clients connected";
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
    asio::post(io, [this] {
        asio::error_code ignored;
        acceptor.close(ignored);
        accept_retry.cancel();
        const std::set<std::shared_ptr<Session>> open = sessions;
        for (const std::shared_ptr<Session>& session : open)
            session->close(ClientState::Disconnected, "disconnected: the server is stopping");
        const std::set<std::shared_ptr<Refusal>> refused = refusals;
        for (const std::shared_ptr<Refusal>& refusal : refused) refusal->close();
    });
    if (!thread.joinable()) return;  // start() failed: nothing ever ran
    thread.join();
    log("server stopped");
}

Server::Server(StreamSource source, ServerSettings settings, LogSink sink)
    : impl_(std::make_unique<Impl>(std::move(source), std::move(settings), std::move(sink))) {}

Server::~Server() {
    stop();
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

const StreamSource& Server::source() const {
    return impl_->source;
}

double Server::threadCpuSeconds() const {
    const std::optional<clockid_t> clock = impl_->cpu_clock.load();
    timespec spent{};
    if (impl_->final_cpu_seconds.load() < 0.0 && clock && clock_gettime(*clock, &spent) == 0)
        return static_cast<double>(spent.tv_sec) + static_cast<double>(spent.tv_nsec) * 1e-9;
    return std::max(impl_->final_cpu_seconds.load(), 0.0);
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
