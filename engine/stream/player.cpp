#include "stream/player.hpp"

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>
#include <utility>

#include "facs/evaluate.hpp"
#include "stream/encoding.hpp"
#include "stream/interpolation.hpp"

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
/// The first bytes of a connection, kept while no packet has come, so that a server that says
/// something in words and closes (a refusal: "server full: ...") is quoted in the failure.
constexpr std::size_t kMaxPreambleBytes = 256;

std::string_view trimmed(std::string_view text) {
    const std::size_t first = text.find_first_not_of(" \t\r\n\f\v");
    if (first == std::string_view::npos) return {};
    return text.substr(first, text.find_last_not_of(" \t\r\n\f\v") - first + 1);
}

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
    Clock::duration duration{};      ///< the transition into it
    std::uint64_t packet_number{0};  ///< its data packet on the connection, from 1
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
    if (!(settings.silence_timeout_seconds >= 0.0 &&
          settings.silence_timeout_seconds <= PlayerSettings::kMaxSilenceTimeoutSeconds))
        problems.push_back(
            {"Silence Timeout",
             "Silence Timeout " + facs::formatNumber(static_cast<float>(std::clamp(
                                      settings.silence_timeout_seconds, -1e9, 1e9))) +
                 " s is outside 0.." +
                 facs::formatNumber(static_cast<float>(PlayerSettings::kMaxSilenceTimeoutSeconds)) +
                 " s (0 never times out)"});
    for (StreamMode mode : settings.extensions)
        if (mode == StreamMode::Full)
            problems.push_back({"Extensions",
                                "'full' is the paper's protocol, not an extension to offer "
                                "(offer changes or keyframes)"});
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
    Impl(PlayerSettings settings_in, PlayerResources resources_in, const Clock& clock_in,
         std::optional<SessionContinuation> continuation_in)
        : continuation(std::move(continuation_in)),
          settings(std::move(settings_in)),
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
        if (continuation && continuation->activations.size() != resources.library.channels().size())
            problems.push_back({"Continuation", "the face to continue has " +
                                                    std::to_string(continuation->activations.size()) +
                                                    " activations for " +
                                                    std::to_string(resources.library.channels().size()) +
                                                    " channels"});
        if (!problems.empty()) throw SettingsError(std::move(problems));
        if (resources.names)
            for (const facs::NamedExpression& named : resources.names->entries())
                names_by_packet.emplace(facs::formatPacket(named.expression), named.name);
        frame.activations.assign(resources.library.channels().size(), 0.0f);
        chain = TransitionChain(frame.activations.size());
        if (continuation) {
            // Jump to the earlier session's face at once: the first key frame starts from there.
            std::optional<Transition> start = Transition{continuation->activations, {}};
            chain.advance(
                clock.now(), [&] { return std::exchange(start, std::nullopt); }, {});
            frame.activations = chain.values();
        }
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
            addLog(LogDirection::Local, LogKind::Info,
                   continuation ? "reconnecting to " + server + " (session " +
                                      std::to_string(continuation->session) + ") after: " +
                                      continuation->reason
                                : "connecting to " + server);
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
            last_heard = expect_since;
            connection = ConnectionState::Streaming;
            addLog(LogDirection::Local, LogKind::Info, "connected to " + server);
            touch();
        }
        decoder = StreamDecoder(paperDuration());
        if (!settings.extensions.empty()) sendHello();
        startRead();
        watchSilence();
    }

    // ---- silence timeout (reader thread) -----------------------------------------------------
    /// Arms the silence timer for a timeout after the server was last heard from. It fires at
    /// most once per timeout, so reading costs nothing extra.
    void watchSilence() {
        if (settings.silence_timeout_seconds <= 0.0 || silence_timer_armed || socket_closed ||
            end_received || stopping)
            return;
        SteadyTime heard;
        {
            std::lock_guard lock(mutex);
            heard = last_heard;
        }
        silence_timer_armed = true;
        silence_timer.expires_at(heard + silenceTimeout());
        silence_timer.async_wait([this](asio::error_code ec) {
            silence_timer_armed = false;
            if (!ec) onSilence();
        });
    }

    void onSilence() {
        if (socket_closed || end_received || stopping) return;
        const SteadyTime now = std::chrono::steady_clock::now();
        bool waiting = false;
        SteadyTime heard;
        {
            std::lock_guard lock(mutex);
            // Paused by flow control, the server is rightly silent: the clock restarts at {-3}.
            waiting = !paused;
            if (!waiting) last_heard = now;
            heard = last_heard;
        }
        if (!waiting || now < heard + silenceTimeout()) {
            watchSilence();
            return;
        }
        fail("no data from the server for " +
             facs::formatNumber(static_cast<float>(settings.silence_timeout_seconds)) +
             " s (the silence timeout) while waiting for the stream after " +
             std::to_string(packets_accepted) + " packet" + (packets_accepted == 1 ? "" : "s") +
             "; the connection is taken for dead");
    }

    SteadyTime::duration silenceTimeout() const {
        return std::chrono::duration_cast<SteadyTime::duration>(
            std::chrono::duration<double>(settings.silence_timeout_seconds));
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
            if (packets_accepted == 0 && preamble.size() < kMaxPreambleBytes)
                preamble.append(buffer.data(), std::min(bytes, kMaxPreambleBytes - preamble.size()));
            std::lock_guard lock(mutex);
            counters.bytes_received += bytes;
            last_heard = arrival;
        }
        for (WireEvent& event : scratch) pending.push_back({std::move(event), arrival});
        processPending();
        if (ec) {
            if (end_received) return;
            const std::string when = " after " + std::to_string(packets_accepted) + " packet" +
                                     (packets_accepted == 1 ? "" : "s");
            // Words and no packet at all: quote them, they are likely the reason ("server full").
            std::string said;
            if (const std::string_view words = trimmed(preamble);
                packets_accepted == 0 && !words.empty() && words.find('{') == std::string::npos)
                said = "; the server said: '" + printable(words, 120) + "'";
            fail(ec == asio::error::eof
                     ? "the server closed the connection before the end of transmission" + when +
                           said
                     : "the connection was lost before the end of transmission" + when + ": " +
                           ec.message() + said);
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
            // Whatever becomes a key frame waits while the Receiver is full, so a server that
            // ignores {-1} fills the kernel's buffer, not ours.
            const WireEvent& next = pending.front().event;
            if (next.kind == WireEvent::Kind::Data ||
                (next.kind == WireEvent::Kind::Extension &&
                 next.extension.type == ExtensionPacket::Type::Timed)) {
                std::lock_guard lock(mutex);
                if (receiver.size() >= static_cast<std::size_t>(settings.buffer_size)) break;
            }
            PendingEvent item = std::move(pending.front());
            pending.pop_front();
            const WireEvent& event = item.event;
            if (event.isPacket()) ++data_packets_seen;
            if (event.kind == WireEvent::Kind::Data) {
                acceptData(event, decoder.paper(event.expression), item.arrival);
            } else if (event.kind == WireEvent::Kind::Extension) {
                acceptExtension(event, item.arrival);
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

    /// An accept or a timed frame. A timed frame the decoder refuses (none was negotiated, or its
    /// time goes back) is rejected and acknowledged like any bad packet.
    void acceptExtension(const WireEvent& event, SteadyTime arrival) {
        std::string problem;
        try {
            if (event.extension.type == ExtensionPacket::Type::Timed) {
                if (settings.extensions.empty())
                    throw DecodeError("a timed frame, but this player offered no extension");
                acceptData(event, decoder.timed(event.extension), arrival);
                return;
            }
            if (event.extension.type == ExtensionPacket::Type::Accept) {
                if (settings.extensions.empty())
                    throw DecodeError("an accept, but this player offered no extension");
                const StreamMode mode = event.extension.mode;
                if (mode != StreamMode::Full &&
                    std::find(settings.extensions.begin(), settings.extensions.end(), mode) ==
                        settings.extensions.end())
                    throw DecodeError("the server accepted '" + std::string(streamModeName(mode)) +
                                      "', which this player did not offer");
                decoder.accept(event.extension);
                std::lock_guard lock(mutex);
                stream_mode = streamModeName(mode);
                ++counters.control_codes_received;
                addLog(LogDirection::Received, LogKind::Control, event.text);
                addLog(LogDirection::Local, LogKind::Info,
                       mode == StreamMode::Full
                           ? "the server sends the paper's packets (no extension)"
                           : "the server sends the " + std::string(streamModeName(mode)) +
                                 " extension: timed frames");
                touch();
                return;
            }
            problem = "a hello from the server";
        } catch (const DecodeError& error) {
            problem = error.what();
        }
        {
            std::lock_guard lock(mutex);
            ++counters.errors;
            if (event.isPacket()) ++counters.packets_rejected;
            addLog(LogDirection::Received, LogKind::Error,
                   "cannot play packet '" + printable(event.text) + "': " + problem);
            touch();
        }
        if (event.isPacket()) send(ControlCode::Ack);
    }

    /// Evaluates a decoded key frame into the Receiver, or rejects it.
    void acceptData(const WireEvent& event, StreamDecoder::KeyFrame decoded, SteadyTime arrival) {
        const facs::Expression expression{std::move(decoded.aus)};
        KeyFrame key;
        key.canonical = facs::formatPacket(expression);
        key.bytes = event.bytes;
        key.duration = decoded.duration;
        key.packet_number = data_packets_seen;
        if (auto named = names_by_packet.find(key.canonical); named != names_by_packet.end())
            key.name = named->second;
        std::vector<std::string> uncalibrated;
        try {
            const facs::Evaluation evaluation =
                facs::evaluate(expression, resources.library,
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
        std::vector<std::uint64_t> entered;  // packet numbers, for the playout observer
        {
            std::lock_guard lock(mutex);
            if (!playout.empty() || receiver.empty()) return;
            const std::size_t count =
                std::min(receiver.size(), static_cast<std::size_t>(settings.player_buffer_size));
            for (std::size_t i = 0; i < count; ++i) {
                if (playout_observer) entered.push_back(receiver.front().packet_number);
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
        if (!entered.empty()) {
            const SteadyTime now = std::chrono::steady_clock::now();
            for (std::uint64_t number : entered) playout_observer(number, now);
        }
        if (resume) send(ControlCode::Resume);
        processPending();
        if (pending.empty()) startRead();
    }

    /// The hello offering settings.extensions: the first bytes on the connection.
    void sendHello() {
        const std::string packet = helloPacket(settings.extensions);
        {
            std::lock_guard lock(mutex);
            counters.bytes_sent += packet.size();
            addLog(LogDirection::Sent, LogKind::Control, packet);
            touch();
        }
        outgoing.push_back(packet);
        write();
    }

    Clock::duration paperDuration() const {
        return std::chrono::duration_cast<Clock::duration>(
            std::chrono::milliseconds(settings.speed_ms));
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
        if (code == ControlCode::Resume) {
            // The server may speak again: the silence timeout runs from here.
            std::lock_guard lock(mutex);
            last_heard = expect_since;
        }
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
        silence_timer.cancel();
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
        frame.reached.clear();
        bool request_refill = false;
        {
            std::lock_guard lock(mutex);
            if (stopped_by_user) {
                chain.halt();
            } else {
                const TransitionChain::NextKeyFrame next = [&]() -> std::optional<Transition> {
                    if (playout.empty()) return std::nullopt;
                    KeyFrame key = std::move(playout.front());
                    playout.pop_front();
                    if (playout.empty()) request_refill = true;  // player_buffer_state -> 0
                    recordFill();
                    frame.key_frame = key.canonical;
                    current_name = key.name;
                    current_bytes = key.bytes;
                    current_refined = key.refined;
                    return Transition{std::move(key.muscles), key.duration};
                };
                const TransitionChain::Reached reached =
                    [&](Clock::time_point start, Clock::time_point, Clock::time_point seen) {
                        ++counters.packets_played;
                        stats.recordPlayed(frame.key_frame, current_name, current_bytes,
                                           secondsBetween(start, seen));
                        frame.reached.push_back(frame.key_frame);
                    };
                chain.advance(now, next, reached);
                frame.activations = chain.values();
                frame.progress = chain.progress();
            }
            const bool interpolating = chain.interpolating();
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
        s.stream_mode = stream_mode;
        s.session = continuation ? continuation->session : 1;
        s.silence_timeout_seconds = settings.silence_timeout_seconds;
        if (last_heard != SteadyTime{})
            s.seconds_since_heard =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - last_heard)
                    .count();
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
    const std::optional<SessionContinuation> continuation;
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
    std::string stream_mode;  ///< accepted after the hello
    SteadyTime last_heard{};  ///< see PlayerSnapshot::seconds_since_heard; {} before connecting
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
    asio::steady_timer silence_timer{io};
    bool silence_timer_armed = false;
    std::string preamble;  ///< the connection's first bytes, while no packet has been accepted
    PacketAssembler assembler{Sender::Server};
    std::array<char, 4096> buffer{};
    std::vector<WireEvent> scratch;
    std::deque<PendingEvent> pending;  ///< events read but not yet taken: bounded by one read
    std::deque<std::string> outgoing;
    std::size_t packets_accepted = 0;
    std::uint64_t data_packets_seen = 0;  ///< data packets on the connection, rejected ones too
    StreamDecoder decoder{Clock::duration::zero()};
    Player::PlayoutObserver playout_observer;  ///< set before start()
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
    TransitionChain chain{0};
    std::string current_name;
    std::size_t current_bytes = 0;
};

Player::Player(PlayerSettings settings, PlayerResources resources, const Clock& clock)
    : impl_(std::make_unique<Impl>(std::move(settings), std::move(resources), clock,
                                   std::nullopt)) {}

Player::Player(PlayerSettings settings, PlayerResources resources, const Clock& clock,
               SessionContinuation continuation)
    : impl_(std::make_unique<Impl>(std::move(settings), std::move(resources), clock,
                                   std::move(continuation))) {}

std::unique_ptr<Player> Player::reconnect() const {
    SessionContinuation next;
    {
        std::lock_guard lock(impl_->mutex);
        next.session = (impl_->continuation ? impl_->continuation->session : 1) + 1;
        next.reason = impl_->last_error.empty()
                          ? "the session was " + std::string(connectionStateName(impl_->connection))
                          : impl_->last_error;
    }
    next.activations = impl_->frame.activations;
    return std::make_unique<Player>(impl_->settings, impl_->resources, impl_->clock,
                                    std::move(next));
}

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

void Player::setPlayoutObserver(PlayoutObserver observer) {
    std::lock_guard lock(impl_->mutex);
    if (impl_->started) throw std::logic_error("Player::setPlayoutObserver() after start()");
    impl_->playout_observer = std::move(observer);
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
        {"stream_mode", snapshot.stream_mode.empty() ? "full" : snapshot.stream_mode},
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
