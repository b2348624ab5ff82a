#include "stream/player.hpp"

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>
#include <utility>

#include "facs/evaluate.hpp"

namespace facsimile::stream {

using asio::ip::tcp;
using SteadyTime = std::chrono::steady_clock::time_point;

namespace {

/// Acknowledgements and codes waiting to be written. Only a server that stopped reading lets
/// this grow; past the limit the player gives up on it rather than buffer without bound.
constexpr std::size_t kMaxOutgoing = 4096;
/// How long stop() waits for {-4} to be written before closing anyway.
constexpr auto kStopFlushTimeout = std::chrono::milliseconds(500);
/// Fill changes closer together than this share one history sample.
constexpr double kFillSampleSeconds = 0.005;
constexpr std::size_t kMaxFillSamples = 12000;
constexpr std::size_t kMaxFlowEvents = 1000;

std::string problemList(const std::vector<SettingsProblem>& problems) {
    std::string text = "invalid player settings: ";
    for (std::size_t i = 0; i < problems.size(); ++i)
        text += (i ? "; " : "") + problems[i].field + ": " + problems[i].message;
    return text;
}

std::string range(const char* field, int value, int low, int high, const char* unit = "") {
    return std::string(field) + " " + std::to_string(value) + unit + " is outside " +
           std::to_string(low) + ".." + std::to_string(high);
}

/// A key frame: one packet, evaluated.
struct KeyFrame {
    std::string canonical;  ///< formatPacket of the received expression
    std::string name;       ///< from PlayerResources::names, or ""
    std::string refined;    ///< blender output, FACS notation
    std::vector<float> muscles;
    std::size_t bytes{0};
};

struct PendingEvent {
    WireEvent event;
    SteadyTime arrival;
};

}  // namespace

std::size_t PlayerSettings::resumeFill() const {
    if (buffer_size <= 0 || threshold_percent <= 0) return 0;
    return static_cast<std::size_t>(buffer_size) * static_cast<std::size_t>(threshold_percent) /
           100;
}

std::vector<SettingsProblem> validate(const PlayerSettings& settings) {
    std::vector<SettingsProblem> problems;
    if (settings.host.empty()) problems.push_back({"IP Address", "the server address is empty"});
    if (settings.port < 1 || settings.port > 65535)
        problems.push_back({"Port", range("port", settings.port, 1, 65535)});
    if (settings.buffer_size < 1 || settings.buffer_size > PlayerSettings::kMaxBufferSize)
        problems.push_back({"Buffer Size", range("Buffer Size", settings.buffer_size, 1,
                                                 PlayerSettings::kMaxBufferSize, " packets")});
    if (settings.player_buffer_size < 1)
        problems.push_back({"Player Buffer Size", "Player Buffer Size " +
                                                      std::to_string(settings.player_buffer_size) +
                                                      " must be at least 1"});
    else if (settings.player_buffer_size > settings.buffer_size && settings.buffer_size >= 1)
        problems.push_back({"Player Buffer Size", "Player Buffer Size " +
                                                      std::to_string(settings.player_buffer_size) +
                                                      " is larger than Buffer Size " +
                                                      std::to_string(settings.buffer_size)});
    if (settings.speed_ms < 1 || settings.speed_ms > 1000)
        problems.push_back(
            {"Player Speed", range("Player Speed", settings.speed_ms, 1, 1000, " ms")});
    if (settings.threshold_percent < 1 || settings.threshold_percent > 100)
        problems.push_back(
            {"Server Buffer Threshold",
             range("Server Buffer Threshold", settings.threshold_percent, 1, 100, "%")});
    if (!(settings.link_bits_per_second > 0.0))
        problems.push_back({"Link", "the link speed must be positive"});
    return problems;
}

SettingsError::SettingsError(std::vector<SettingsProblem> problems)
    : std::invalid_argument(problemList(problems)), problems_(std::move(problems)) {}

std::string_view connectionStateName(ConnectionState state) {
    switch (state) {
        case ConnectionState::Idle:
            return "idle";
        case ConnectionState::Connecting:
            return "connecting";
        case ConnectionState::Streaming:
            return "streaming";
        case ConnectionState::Ended:
            return "ended";
        case ConnectionState::Stopped:
            return "stopped";
        case ConnectionState::Failed:
            return "failed";
    }
    return "idle";
}

class Player::Impl {
  public:
    Impl(PlayerSettings settings_in, PlayerResources resources_in, const Clock& clock_in)
        : settings(std::move(settings_in)),
          resources(std::move(resources_in)),
          clock(clock_in),
          epoch(clock_in.now()),
          resume_fill(settings.resumeFill()),
          server(formatHostPort(settings.host, settings.port)) {
        std::vector<SettingsProblem> problems = validate(settings);
        if (settings.use_rules && !resources.rules)
            problems.push_back(
                {"Use Co-Occurrence Rules", "rules are enabled but none were loaded"});
        if (resources.library.channels().empty())
            problems.push_back({"AU library", "the AU library has no muscle channels"});
        if (!problems.empty()) throw SettingsError(std::move(problems));
        if (resources.names)
            for (const facs::NamedExpression& named : resources.names->entries())
                names_by_packet.emplace(facs::formatPacket(named.expression), named.name);
        frame.activations.assign(resources.library.channels().size(), 0.0f);
        from = to = frame.activations;
    }

    ~Impl() { shutdown(); }

    // ---- any thread -------------------------------------------------------------------------
    double sinceEpoch() const { return secondsBetween(epoch, clock.now()); }

    /// Marks a change for snapshot readers. Caller holds `mutex`.
    void touch() {
        ++version;
        changed.notify_all();
    }

    void addLog(LogDirection direction, LogKind kind, std::string text) {
        log.push_back({sinceEpoch(), direction, kind, std::move(text)});
        if (log.size() > Player::kLogCapacity) {
            log.pop_front();
            ++log_dropped;
        }
    }

    void recordFill() {
        const double now = sinceEpoch();
        if (!fill_history.empty() && now - fill_history.back().seconds < kFillSampleSeconds) {
            fill_history.back().receiver_fill = receiver.size();
            fill_history.back().playout_fill = playout.size();
        } else {
            fill_history.push_back({now, receiver.size(), playout.size()});
        }
        while (!fill_history.empty() &&
               (fill_history.size() > kMaxFillSamples ||
                fill_history.front().seconds < now - Player::kHistorySeconds))
            fill_history.pop_front();
    }

    void recordFlow(bool pause) {
        const double now = sinceEpoch();
        flow_events.push_back({now, pause, receiver.size()});
        while (!flow_events.empty() &&
               (flow_events.size() > kMaxFlowEvents ||
                flow_events.front().seconds < now - Player::kHistorySeconds))
            flow_events.pop_front();
    }

    bool terminal() const {
        return connection == ConnectionState::Ended || connection == ConnectionState::Stopped ||
               connection == ConnectionState::Failed;
    }

    bool finishedLocked() const {
        return terminal() && receiver.empty() && playout.empty() && current_frame_state == 0;
    }

    // ---- lifecycle (caller's thread) --------------------------------------------------------
    void start() {
        {
            std::lock_guard lock(mutex);
            if (started) throw std::logic_error("Player::start() called twice");
            started = true;
            connection = ConnectionState::Connecting;
            addLog(LogDirection::Local, LogKind::Info, "connecting to " + server);
            touch();
        }
        work.emplace(asio::make_work_guard(io));
        thread = std::thread([this] { runReader(); });
    }

    void shutdown() {
        {
            std::lock_guard lock(mutex);
            if (!started || shut_down) return;
            shut_down = true;
        }
        asio::post(io, [this] { userStop(); });
        thread.join();
    }

    // ---- AU Reader (reader thread) ----------------------------------------------------------
    void runReader() {
        resolver.async_resolve(
            settings.host, std::to_string(settings.port),
            [this](asio::error_code ec, const tcp::resolver::results_type& results) {
                if (stopping) return;
                if (ec) {
                    fail("cannot resolve '" + settings.host + "': " + ec.message());
                    return;
                }
                asio::async_connect(socket, results,
                                    [this](asio::error_code connect_ec, const tcp::endpoint&) {
                                        connect_timer.cancel();
                                        onConnected(connect_ec);
                                    });
            });
        connect_timer.expires_after(Player::kConnectTimeout);
        connect_timer.async_wait([this](asio::error_code ec) {
            if (ec || connected || stopping) return;
            connect_timed_out = true;
            asio::error_code ignored;
            resolver.cancel();
            socket.close(ignored);
        });
        while (true) {
            try {
                io.run();
                return;
            } catch (const std::exception& error) {
                fail(std::string("internal error in the AU Reader: ") + error.what());
            }
        }
    }

    void onConnected(asio::error_code ec) {
        if (stopping) return;
        if (ec) {
            fail("cannot connect to " + server + ": " +
                 (connect_timed_out ? std::string("timed out") : ec.message()));
            return;
        }
        connected = true;
        asio::error_code ignored;
        socket.set_option(tcp::no_delay(true), ignored);
        expect_since = std::chrono::steady_clock::now();
        {
            std::lock_guard lock(mutex);
            connection = ConnectionState::Streaming;
            addLog(LogDirection::Local, LogKind::Info, "connected to " + server);
            touch();
        }
        startRead();
    }

    void startRead() {
        if (reading || !connected || socket_closed || end_received || stopping) return;
        reading = true;
        socket.async_read_some(asio::buffer(buffer),
                               [this](asio::error_code ec, std::size_t n) { onRead(ec, n); });
    }

    void onRead(asio::error_code ec, std::size_t bytes) {
        reading = false;
        if (stopping || socket_closed) return;
        const SteadyTime arrival = std::chrono::steady_clock::now();
        scratch.clear();
        if (ec) {
            assembler.finish(scratch);
        } else {
            assembler.feed(std::string_view(buffer.data(), bytes), scratch);
            std::lock_guard lock(mutex);
            counters.bytes_received += bytes;
        }
        for (WireEvent& event : scratch) pending.push_back({std::move(event), arrival});
        processPending();
        if (ec) {
            if (end_received) return;
            const std::string when = " after " + std::to_string(packets_accepted) + " packet" +
                                     (packets_accepted == 1 ? "" : "s");
            fail(ec == asio::error::eof
                     ? "the server closed the connection before the end of transmission" + when
                     : "the connection was lost before the end of transmission" + when + ": " +
                           ec.message());
            return;
        }
        if (pending.empty()) startRead();
        // Otherwise the Receiver is full: leave the rest in the socket until refill() makes room.
    }

    /// Moves events into the Receiver while it has room. Not re-entered: accepting a packet may
    /// refill Playout, which calls back here; the outer loop carries on instead.
    void processPending() {
        if (processing_pending) return;
        processing_pending = true;
        while (!pending.empty() && !stopping) {
            if (pending.front().event.kind == WireEvent::Kind::Data) {
                std::lock_guard lock(mutex);
                if (receiver.size() >= static_cast<std::size_t>(settings.buffer_size)) break;
            }
            PendingEvent item = std::move(pending.front());
            pending.pop_front();
            const WireEvent& event = item.event;
            if (event.kind == WireEvent::Kind::Data) {
                acceptData(event, item.arrival);
            } else if (event.kind == WireEvent::Kind::Control) {
                // The assembler yields only {-2} from a server.
                {
                    std::lock_guard lock(mutex);
                    end_received = true;
                    ++counters.control_codes_received;
                    connection = ConnectionState::Ended;
                    addLog(LogDirection::Received, LogKind::Control, event.text);
                    addLog(LogDirection::Local, LogKind::Info,
                           "end of transmission after " + std::to_string(packets_accepted) +
                               " packets");
                    touch();
                }
                pending.clear();
                closeWhenFlushed();
            } else {
                {
                    std::lock_guard lock(mutex);
                    ++counters.errors;
                    if (event.isPacket()) ++counters.packets_rejected;
                    addLog(LogDirection::Received, LogKind::Error, event.reason);
                    touch();
                }
                // A rejected packet is still a packet received: acknowledge it so that a
                // stop-and-wait server goes on with the next one.
                if (event.isPacket()) send(ControlCode::Ack);
            }
        }
        processing_pending = false;
    }

    /// Evaluates a data packet into the Receiver, or rejects it.
    void acceptData(const WireEvent& event, SteadyTime arrival) {
        KeyFrame key;
        key.canonical = facs::formatPacket(event.expression);
        key.bytes = event.bytes;
        if (auto named = names_by_packet.find(key.canonical); named != names_by_packet.end())
            key.name = named->second;
        std::vector<std::string> uncalibrated;
        try {
            const facs::Evaluation evaluation =
                facs::evaluate(event.expression, resources.library,
                               settings.use_rules ? &*resources.rules : nullptr, settings.mixer);
            key.refined = facs::formatFacs(evaluation.blend.output);
            key.muscles = facs::toDense(evaluation.muscles, resources.library.channels());
            uncalibrated = evaluation.uncalibrated;
        } catch (const std::exception& error) {
            {
                std::lock_guard lock(mutex);
                ++counters.errors;
                ++counters.packets_rejected;
                addLog(LogDirection::Received, LogKind::Error,
                       "cannot play packet '" + printable(event.text) + "': " + error.what());
                touch();
            }
            send(ControlCode::Ack);
            return;
        }
        // Packets that came in one read with an earlier one were already waiting: 0.
        const double receive_seconds =
            std::max(0.0, std::chrono::duration<double>(arrival - expect_since).count());
        ++packets_accepted;
        bool pause = false;
        bool refill_now = false;
        {
            std::lock_guard lock(mutex);
            addLog(LogDirection::Received, LogKind::Data, event.text);
            for (const std::string& token : uncalibrated) {
                // Once per AU and side, whatever its intensity: "L12:0.3" -> "L12".
                const std::string unit = token.substr(0, token.find_first_not_of("LR0123456789"));
                if (reported_uncalibrated.insert(unit).second)
                    addLog(LogDirection::Local, LogKind::Info,
                           "AU " + unit + " is not in the AU library; it moves nothing");
            }
            ++counters.packets_received;
            stats.recordReceived(key.canonical, key.name, key.bytes, receive_seconds);
            receiver.push_back(std::move(key));
            if (receiver.size() >= static_cast<std::size_t>(settings.buffer_size) && !paused) {
                paused = true;
                pause = true;
                ++counters.pauses;
                recordFlow(true);
            }
            recordFill();
            refill_now = playout.empty();
            touch();
        }
        // Pause first: TCP keeps the order, so the server sees the pause before the
        // acknowledgement that would let it send the next packet.
        if (pause) send(ControlCode::Pause);
        send(ControlCode::Ack);
        if (refill_now) refill();
    }

    /// player_buffer_state is 0: moves up to Player Buffer Size key frames to Playout, then
    /// resumes the server if the Receiver has drained to the threshold.
    void refill() {
        if (stopping) return;
        bool resume = false;
        {
            std::lock_guard lock(mutex);
            if (!playout.empty() || receiver.empty()) return;
            const std::size_t count =
                std::min(receiver.size(), static_cast<std::size_t>(settings.player_buffer_size));
            for (std::size_t i = 0; i < count; ++i) {
                playout.push_back(std::move(receiver.front()));
                receiver.pop_front();
            }
            if (paused && receiver.size() <= resume_fill &&
                connection == ConnectionState::Streaming) {
                paused = false;
                resume = true;
                ++counters.resumes;
                recordFlow(false);
            }
            recordFill();
            touch();
        }
        if (resume) send(ControlCode::Resume);
        processPending();
        if (pending.empty()) startRead();
    }

    void send(ControlCode code) {
        if (!connected || socket_closed || close_when_flushed) return;
        const std::string_view packet = controlPacket(code);
        {
            std::lock_guard lock(mutex);
            counters.bytes_sent += packet.size();
            if (code == ControlCode::Ack) ++counters.acks_sent;
            addLog(LogDirection::Sent, LogKind::Control, std::string(packet));
            touch();
        }
        // An acknowledgement or a resume lets the server send: the next receive time runs from
        // here.
        if (code == ControlCode::Ack || code == ControlCode::Resume)
            expect_since = std::chrono::steady_clock::now();
        outgoing.emplace_back(packet);
        if (outgoing.size() > kMaxOutgoing) {
            fail("the server has stopped reading: " + std::to_string(outgoing.size()) +
                 " control packets are waiting to be sent");
            return;
        }
        write();
    }

    void write() {
        if (writing || outgoing.empty() || socket_closed) return;
        writing = true;
        asio::async_write(socket, asio::buffer(outgoing.front()),
                          [this](asio::error_code ec, std::size_t) { onWritten(ec); });
    }

    void onWritten(asio::error_code ec) {
        writing = false;
        if (socket_closed) return;
        if (ec) {
            if (!end_received && !stopping)
                fail("connection lost while sending: " + ec.message());
            else
                closeSocket();
            return;
        }
        outgoing.pop_front();
        if (!outgoing.empty()) {
            write();
        } else if (close_when_flushed) {
            closeSocket();
        }
    }

    /// Closes once everything queued has been written (at once if nothing is).
    void closeWhenFlushed() {
        close_when_flushed = true;
        if (!writing) closeSocket();
    }

    void closeSocket() {
        if (socket_closed) return;
        socket_closed = true;
        asio::error_code ignored;
        socket.shutdown(tcp::socket::shutdown_both, ignored);
        socket.close(ignored);
        stop_timer.cancel();
    }

    /// Connection failed or died: play what there is, report why.
    void fail(const std::string& why) {
        // Events already read stay pending: refill() still plays them.
        closeSocket();
        std::lock_guard lock(mutex);
        if (connection == ConnectionState::Connecting || connection == ConnectionState::Streaming) {
            connection = ConnectionState::Failed;
            last_error = why;
        }
        ++counters.errors;
        addLog(LogDirection::Local, LogKind::Error, why);
        touch();
    }

    /// The user's stop, and the destructor's: on the reader thread.
    void userStop() {
        const bool was_streaming = connected && !socket_closed && !end_received;
        stopping = true;
        resolver.cancel();
        connect_timer.cancel();
        pending.clear();
        {
            std::lock_guard lock(mutex);
            if (connection == ConnectionState::Connecting ||
                connection == ConnectionState::Streaming)
                connection = ConnectionState::Stopped;
            counters.packets_discarded += receiver.size() + playout.size();
            receiver.clear();
            playout.clear();
            paused = false;
            stopped_by_user = true;
            current_frame_state = 0;
            addLog(LogDirection::Local, LogKind::Info, "stopped by the user");
            recordFill();
            touch();
        }
        if (was_streaming) {
            // Written directly: send() refuses once stopping has begun closing.
            const std::string_view packet = controlPacket(ControlCode::Stop);
            {
                std::lock_guard lock(mutex);
                counters.bytes_sent += packet.size();
                addLog(LogDirection::Sent, LogKind::Control, std::string(packet));
                touch();
            }
            outgoing.emplace_back(packet);
            write();
            closeWhenFlushed();
            stop_timer.expires_after(kStopFlushTimeout);
            stop_timer.async_wait([this](asio::error_code ec) {
                if (!ec) closeSocket();
            });
        } else {
            closeSocket();
        }
        work.reset();
    }

    // ---- Playback Controller (main thread) --------------------------------------------------
    const PlaybackFrame& update() {
        const Clock::time_point now = clock.now();
        const auto speed = std::chrono::duration_cast<Clock::duration>(
            std::chrono::milliseconds(settings.speed_ms));
        frame.reached.clear();
        bool request_refill = false;
        {
            std::lock_guard lock(mutex);
            if (stopped_by_user) {
                interpolating = false;
            } else {
                std::optional<Clock::time_point> chain_from;
                while (true) {
                    if (interpolating) {
                        const Clock::time_point end = transition_start + speed;
                        if (now < end) {
                            const double t = std::chrono::duration<double>(now - transition_start) /
                                             std::chrono::duration<double>(speed);
                            frame.progress = std::clamp(t, 0.0, 1.0);
                            for (std::size_t i = 0; i < frame.activations.size(); ++i)
                                frame.activations[i] =
                                    from[i] +
                                    (to[i] - from[i]) * static_cast<float>(frame.progress);
                            break;
                        }
                        frame.activations = to;
                        frame.progress = 1.0;
                        interpolating = false;
                        ++counters.packets_played;
                        stats.recordPlayed(frame.key_frame, current_name, current_bytes,
                                           secondsBetween(transition_start, now));
                        frame.reached.push_back(frame.key_frame);
                        chain_from = end;
                    }
                    if (playout.empty()) break;
                    KeyFrame key = std::move(playout.front());
                    playout.pop_front();
                    if (playout.empty()) request_refill = true;  // player_buffer_state -> 0
                    recordFill();
                    from = frame.activations;
                    to = std::move(key.muscles);
                    transition_start = chain_from ? *chain_from : now;
                    chain_from.reset();
                    interpolating = true;
                    frame.progress = 0.0;
                    frame.key_frame = key.canonical;
                    current_name = key.name;
                    current_bytes = key.bytes;
                    current_refined = key.refined;
                }
            }
            frame.current_frame_state = interpolating ? 1 : 0;
            // Progress moves every frame; waiters only care when a key frame starts or ends.
            const bool state_changed = current_frame_state != frame.current_frame_state ||
                                       !frame.reached.empty() || key_frame != frame.key_frame;
            current_frame_state = frame.current_frame_state;
            progress = frame.progress;
            key_frame = frame.key_frame;
            if (state_changed) touch();
            if (stopped_by_user) request_refill = false;
        }
        if (request_refill) asio::post(io, [this] { refill(); });
        return frame;
    }

    PlayerSnapshot snapshot() const {
        std::lock_guard lock(mutex);
        PlayerSnapshot s;
        s.version = version;
        s.seconds = sinceEpoch();
        s.connection = connection;
        s.server = server;
        s.last_error = last_error;
        s.receiver_fill = receiver.size();
        s.receiver_capacity = static_cast<std::size_t>(settings.buffer_size);
        s.playout_fill = playout.size();
        s.playout_capacity = static_cast<std::size_t>(settings.player_buffer_size);
        s.threshold_percent = settings.threshold_percent;
        s.resume_fill = resume_fill;
        s.paused_by_flow_control = paused;
        s.player_buffer_state = playout.empty() ? 0 : 1;
        s.current_frame_state = current_frame_state;
        s.interpolation_progress = progress;
        s.current_key_frame = key_frame;
        s.current_refined = current_refined;
        s.finished = finishedLocked();
        s.counters = counters;
        s.expressions = stats.rows();
        s.flow_events.assign(flow_events.begin(), flow_events.end());
        s.fill_history.assign(fill_history.begin(), fill_history.end());
        s.log.assign(log.begin(), log.end());
        s.log_dropped = log_dropped;
        return s;
    }

    // ---- configuration (immutable after construction) ---------------------------------------
    const PlayerSettings settings;
    const PlayerResources resources;
    const Clock& clock;
    const Clock::time_point epoch;
    const std::size_t resume_fill;
    const std::string server;
    std::map<std::string, std::string> names_by_packet;

    // ---- shared between the reader and the controller: guarded by `mutex` ------------------
    mutable std::mutex mutex;
    mutable std::condition_variable changed;
    std::uint64_t version = 0;
    bool started = false;
    bool shut_down = false;
    ConnectionState connection = ConnectionState::Idle;
    std::string last_error;
    std::deque<KeyFrame> receiver;
    std::deque<KeyFrame> playout;
    bool paused = false;
    bool stopped_by_user = false;
    SessionCounters counters;
    StatisticsTable stats;
    std::deque<FlowEvent> flow_events;
    std::deque<FillSample> fill_history;
    std::deque<LogEntry> log;
    std::uint64_t log_dropped = 0;
    std::set<std::string> reported_uncalibrated;
    int current_frame_state = 0;  ///< published by update()
    double progress = 0.0;        ///< published by update()
    std::string key_frame;        ///< published by update()
    std::string current_refined;  ///< published by update()

    // ---- reader thread only ------------------------------------------------------------------
    asio::io_context io;
    std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work;
    tcp::resolver resolver{io};
    tcp::socket socket{io};
    asio::steady_timer connect_timer{io};
    asio::steady_timer stop_timer{io};
    PacketAssembler assembler{Sender::Server};
    std::array<char, 4096> buffer{};
    std::vector<WireEvent> scratch;
    std::deque<PendingEvent> pending;  ///< events read but not yet taken: bounded by one read
    std::deque<std::string> outgoing;
    std::size_t packets_accepted = 0;
    SteadyTime expect_since{};
    bool connected = false;
    bool connect_timed_out = false;
    bool reading = false;
    bool processing_pending = false;
    bool writing = false;
    bool socket_closed = false;
    bool close_when_flushed = false;
    bool end_received = false;
    bool stopping = false;
    std::thread thread;

    // ---- main thread only ---------------------------------------------------------------------
    PlaybackFrame frame;
    std::vector<float> from;
    std::vector<float> to;
    Clock::time_point transition_start{};
    bool interpolating = false;
    std::string current_name;
    std::size_t current_bytes = 0;
};

Player::Player(PlayerSettings settings, PlayerResources resources, const Clock& clock)
    : impl_(std::make_unique<Impl>(std::move(settings), std::move(resources), clock)) {}

Player::~Player() = default;

void Player::start() {
    impl_->start();
}

void Player::stop() {
    impl_->shutdown();
}

const PlaybackFrame& Player::update() {
    return impl_->update();
}

const PlaybackFrame& Player::frame() const {
    return impl_->frame;
}

std::map<std::string, float> Player::activationsByName() const {
    std::map<std::string, float> result;
    const auto& channels = impl_->resources.library.channels().channels();
    for (std::size_t i = 0; i < channels.size(); ++i)
        result[channels[i].name] = impl_->frame.activations[i];
    return result;
}

const facs::ChannelSet& Player::channels() const {
    return impl_->resources.library.channels();
}

const PlayerSettings& Player::settings() const {
    return impl_->settings;
}

PlayerSnapshot Player::snapshot() const {
    return impl_->snapshot();
}

bool Player::finished() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->finishedLocked();
}

std::uint64_t Player::waitForChange(std::uint64_t seen_version,
                                    std::chrono::milliseconds timeout) const {
    std::unique_lock lock(impl_->mutex);
    impl_->changed.wait_for(lock, timeout, [&] { return impl_->version != seen_version; });
    return impl_->version;
}

std::string statisticsJson(const PlayerSnapshot& snapshot, const PlayerSettings& settings) {
    using nlohmann::ordered_json;
    ordered_json json;
    json["format"] = "facsimile.player-statistics";
    json["version"] = 1;
    json["settings"] = {
        {"server", snapshot.server},
        {"buffer_size", settings.buffer_size},
        {"player_buffer_size", settings.player_buffer_size},
        {"player_speed_ms", settings.speed_ms},
        {"server_buffer_threshold_percent", settings.threshold_percent},
        {"co_occurrence_rules", settings.use_rules},
        {"mixer", std::string(facs::mixerName(settings.mixer))},
        {"link_bits_per_second", settings.link_bits_per_second},
    };
    const SessionCounters& c = snapshot.counters;
    json["session"] = {
        {"state", std::string(connectionStateName(snapshot.connection))},
        {"error", snapshot.last_error},
        {"seconds", snapshot.seconds},
        {"packets_received", c.packets_received},
        {"packets_played", c.packets_played},
        {"packets_rejected", c.packets_rejected},
        {"packets_discarded", c.packets_discarded},
        {"errors", c.errors},
        {"pauses", c.pauses},
        {"resumes", c.resumes},
        {"acks_sent", c.acks_sent},
        {"bytes_received", c.bytes_received},
        {"bytes_sent", c.bytes_sent},
    };
    ordered_json rows = ordered_json::array();
    for (const ExpressionStats& row : snapshot.expressions) {
        const double bps = row.bandwidthBitsPerSecond();
        rows.push_back({
            {"expression", row.expression},
            {"name", row.name},
            {"received", row.received},
            {"played", row.played},
            {"bytes_per_packet", row.bytesPerPacket()},
            {"mean_receive_seconds", row.meanReceiveSeconds()},
            {"mean_playback_seconds", row.meanPlaybackSeconds()},
            {"bandwidth_bits_per_second", bps},
            {"bandwidth_percent", bandwidthPercent(bps, settings.link_bits_per_second)},
        });
    }
    json["expressions"] = std::move(rows);
    return json.dump(2) + "\n";
}

}  // namespace facsimile::stream
