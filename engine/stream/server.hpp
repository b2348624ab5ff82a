#pragma once
// The AU stream server: serves one FrameSource (frame_source.hpp: a recorded script or OpenFace
// CSV, or a live feed) to any number of TCP clients, each with its own cursor, position and flow
// control (docs/protocol.md). Frames are taken from a client's cursor as its pace and flow control
// allow, and encoded (full, changes or keyframes) one by one as they come.
//
// Per client: at most `window` packets unacknowledged (1 = the paper's stop and wait); {-1}
// pauses sending until {-3}; {-4} ends that client; after the last packet is acknowledged the
// server sends {-2} (or, with `loop`, starts again from the first packet). Timed sources (OpenFace
// CSV) follow their timestamps and `rate_hz` sets a fixed pace instead; a client held back by flow
// control picks up at its own pace again rather than bursting to catch up.
//
// Threading: start() binds on the calling thread, then `threads` server threads (I/O workers) run
// the connections with asynchronous I/O, so a slow or dead client never blocks the others. The
// first worker also accepts, handing each new connection to the next worker in turn; a connection
// stays on its worker. With more than one thread, the source's open() and cursors are used from
// several workers (each cursor by one). All public functions are thread-safe. The log sink is
// called from start()'s caller (the "listening on" line) and then from the server threads, one
// call at a time (it is locked); it must not call back into the Server.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "stream/encoding.hpp"
#include "stream/frame_source.hpp"
#include "stream/protocol.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

/// The server cannot start: bad settings (problems() names each field), a source with nothing to
/// send, or the address cannot be bound.
class ServerError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
    /// "cannot serve: " and each problem in the engine's own names (serverFieldName).
    explicit ServerError(std::vector<ServerProblem> problems);
    const std::vector<ServerProblem>& problems() const { return problems_; }

  private:
    std::vector<ServerProblem> problems_;
};

struct ServerSettings {
    std::string host = "127.0.0.1";  ///< loopback unless the user asks for more
    int port = kDefaultPort;         ///< 0 takes a free port; see Server::port()
    bool loop = false;               ///< start the source again instead of sending {-2}
    std::optional<double> rate_hz;   ///< fixed pace in packets per second; overrides timestamps
    int window = 1;                  ///< packets a client may have unacknowledged, 1..kMaxWindow
    /// The extension mode (changes, keyframes, live) and its settings, for clients whose hello
    /// offers it; everyone else gets the paper's packets. Full (the default) never leaves the
    /// paper. Needs a timed source or `rate_hz`.
    EncoderSettings encoding;

    /// I/O threads; clients are spread over them in turn as they connect, each served wholly by
    /// one (its own flow control, pacing and timers). 1 is the single server thread.
    int threads = 1;
    /// Connections served at once; one more is told "server full: ..." in a line and closed.
    int max_clients = 64;
    /// A client that leaves a packet unacknowledged this long while not paused is taken for dead
    /// (hung, or its host gone) and closed, freeing its slot; 0 never. A paused client is never
    /// timed out: its silence is flow control.
    double ack_timeout_seconds = 60.0;
    /// Packets for a client are held up to this long and written together, one segment for
    /// all (docs/protocol.md "Headers"): fewer TCP/IP headers for at most this much more delay.
    /// 0 writes each at once. Only packets the window lets out together can share a segment.
    double coalesce_seconds = 0.0;

    static constexpr int kMaxWindow = 1000;
    static constexpr double kMaxCoalesceSeconds = 1.0;
    static constexpr double kMinRateHz = 0.001;
    static constexpr double kMaxRateHz = 10000.0;
    static constexpr int kMaxClients = 10000;
    static constexpr int kMaxThreads = 256;
    static constexpr double kMaxAckTimeoutSeconds = 86400.0;
    /// Bad input logged per client; later errors are only counted (ClientStatus::errors), so a
    /// flood of garbage cannot flood the log.
    static constexpr std::size_t kMaxLoggedErrorsPerClient = 20;
};

/// Problems with `settings`; empty when they are usable.
std::vector<ServerProblem> validate(const ServerSettings& settings);

enum class ClientState { Streaming, Paused, Ended, Stopped, Disconnected };
std::string_view clientStateName(ClientState state);

/// One client as the server sees it.
struct ClientStatus {
    std::uint64_t id{0};  ///< 1, 2, ... in order of connection
    std::string address;  ///< "127.0.0.1:50312"
    ClientState state{ClientState::Streaming};
    bool connected{true};  ///< false once the server has closed the connection
    std::size_t packets_sent{0};
    std::size_t packets_acknowledged{0};
    std::size_t in_flight{0};  ///< sent, not yet acknowledged
    std::size_t position{0};   ///< frames taken from the source in this pass
    std::size_t passes{0};     ///< completed passes over the source (grows with `loop`)
    std::size_t errors{0};     ///< bad input from the client
    std::uint64_t bytes_sent{0};
    StreamMode mode{StreamMode::Full};  ///< what it gets: full until a hello is granted
};

class Server {
  public:
    using LogSink = std::function<void(const std::string& line)>;

    /// Throws ServerError listing every problem in `settings`, or for a source with no frames.
    Server(std::shared_ptr<FrameSource> source, ServerSettings settings, LogSink sink = {});
    /// A recorded source (RecordedSource).
    Server(StreamSource source, ServerSettings settings, LogSink sink = {});
    /// Stops the server if it is running.
    ~Server();
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    /// Binds and listens, logs "listening on HOST:PORT", then serves on the server thread. Throws
    /// ServerError "cannot listen on HOST:PORT: reason". Call once.
    void start();
    /// Closes the listener and every connection (clients see the connection close without {-2})
    /// and joins the server thread. Idempotent.
    void stop();
    bool running() const;

    /// The bound port (the free port chosen for port 0); 0 before start().
    std::uint16_t port() const;
    /// "HOST:PORT" as bound.
    std::string address() const;
    const FrameSource& source() const;

    /// Every client connected so far (finished ones too, the most recent 256), by id.
    std::vector<ClientStatus> clients() const;

    /// CPU time the server threads have used so far, together, in seconds (0 before start()).
    double threadCpuSeconds() const;

    /// Measurement hook: called on the client's server thread (with several threads, at the same
    /// time for clients on different threads) as each data packet is handed to a client's
    /// socket, with the client's id, the packet's number on that connection (1, 2, ...) and the
    /// steady-clock time. Set it before start(); it must be quick and must not call back into the
    /// Server.
    using SendObserver = std::function<void(std::uint64_t client, std::uint64_t packet_number,
                                            std::chrono::steady_clock::time_point)>;
    void setSendObserver(SendObserver observer);

  private:
    class Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace facsimile::stream
