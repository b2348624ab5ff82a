#pragma once
// Loopback fixtures for the network tests (test_network.cpp, test_extension_network.cpp,
// test_faults.cpp): a test library, a server log to search, a bare TCP peer and listener like
// `nc` to misbehave with, and bounded waits. Every wait gives up after kTimeout, so a broken test
// fails instead of hanging.

#include <doctest/doctest.h>
#include <sys/socket.h>

#include <algorithm>
#include <asio.hpp>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "facs/library.hpp"
#include "stream/player.hpp"
#include "stream/server.hpp"

namespace net_fixture {

using namespace std::chrono_literals;
using SteadyClock = std::chrono::steady_clock;
using asio::ip::tcp;

/// Generous, for sanitizer builds on a loaded machine; the tests take far less.
inline constexpr auto kTimeout = 30s;

/// Four channels, five AUs: independent of the shipped calibration.
inline facsimile::stream::PlayerResources testResources() {
    using namespace facsimile;
    facs::AuLibrary library(facs::ChannelSet(
        {{"Brow", 0.0f, 1.0f}, {"Lid", 0.0f, 1.0f}, {"Smile", 0.0f, 1.0f}, {"Jaw", 0.0f, 1.0f}}));
    library.record(facs::AuKey(1), {{"Brow", 1.0f}});
    library.record(facs::AuKey(2), {{"Brow", 0.5f}});
    library.record(facs::AuKey(5), {{"Lid", 1.0f}});
    library.record(facs::AuKey(12), {{"Smile", 1.0f}});
    library.record(facs::AuKey(26), {{"Jaw", 1.0f}});
    facsimile::stream::PlayerResources resources;
    resources.library = std::move(library);
    return resources;
}

inline facsimile::stream::PlayerSettings playerSettings(std::uint16_t port, int speed_ms = 1) {
    facsimile::stream::PlayerSettings settings;
    settings.port = port;
    settings.speed_ms = speed_ms;
    settings.use_rules = false;
    return settings;
}

/// `count` packets cycling through AU 1, 5, 12 and 26.
inline facsimile::stream::StreamSource script(int count) {
    std::string text;
    const char* aus[] = {"1", "5", "12", "26"};
    for (int i = 0; i < count; ++i) text += std::string(aus[i % 4]) + "\n";
    return facsimile::stream::parseScript(text, "faults.txt", nullptr);
}

/// Polls `predicate` until it holds or kTimeout passes.
template <class Predicate>
bool eventually(Predicate predicate, std::chrono::milliseconds limit = kTimeout) {
    const auto deadline = SteadyClock::now() + limit;
    while (!predicate()) {
        if (SteadyClock::now() > deadline) return false;
        std::this_thread::sleep_for(2ms);
    }
    return true;
}

/// Collects a server's log lines; thread-safe.
class ServerLog {
  public:
    facsimile::stream::Server::LogSink sink() {
        return [this](const std::string& line) {
            std::lock_guard lock(mutex_);
            lines_.push_back(line);
        };
    }
    std::size_t count(std::string_view text) const {
        std::lock_guard lock(mutex_);
        return static_cast<std::size_t>(std::count_if(
            lines_.begin(), lines_.end(),
            [&](const std::string& line) { return line.find(text) != std::string::npos; }));
    }
    bool contains(std::string_view text) const { return count(text) > 0; }
    bool waitFor(std::string_view text) const {
        return eventually([&] { return contains(text); });
    }
    std::size_t size() const {
        std::lock_guard lock(mutex_);
        return lines_.size();
    }
    std::string all() const {
        std::lock_guard lock(mutex_);
        std::string text;
        for (const std::string& line : lines_) text += line + "\n";
        return text;
    }

  private:
    mutable std::mutex mutex_;
    std::vector<std::string> lines_;
};

/// A started server on a free loopback port (or `port`, to restart one where it was).
inline std::unique_ptr<facsimile::stream::Server> startServer(
    facsimile::stream::StreamSource source, ServerLog& log,
    facsimile::stream::ServerSettings settings = {}, std::uint16_t port = 0) {
    settings.host = "127.0.0.1";
    settings.port = port;
    auto server =
        std::make_unique<facsimile::stream::Server>(std::move(source), settings, log.sink());
    server->start();
    return server;
}

/// A started server on a free loopback port serving a live source (a tracker's feed).
inline std::unique_ptr<facsimile::stream::Server> startLiveServer(
    std::shared_ptr<facsimile::stream::FrameSource> source, ServerLog& log,
    facsimile::stream::ServerSettings settings = {}) {
    settings.host = "127.0.0.1";
    settings.port = 0;
    auto server =
        std::make_unique<facsimile::stream::Server>(std::move(source), settings, log.sink());
    server->start();
    return server;
}

inline std::optional<facsimile::stream::ClientStatus> clientStatus(
    const facsimile::stream::Server& server, std::uint64_t id) {
    for (const facsimile::stream::ClientStatus& status : server.clients())
        if (status.id == id) return status;
    return std::nullopt;
}

/// Waits until the player's snapshot satisfies `predicate`, or kTimeout.
template <class Predicate>
bool waitUntil(const facsimile::stream::Player& player, Predicate predicate) {
    const auto deadline = SteadyClock::now() + kTimeout;
    while (true) {
        const facsimile::stream::PlayerSnapshot snapshot = player.snapshot();
        if (predicate(snapshot)) return true;
        if (SteadyClock::now() > deadline) return false;
        player.waitForChange(snapshot.version, 20ms);
    }
}

/// Drives the Playback Controller with a manual clock, `step` a frame, until the session is over;
/// returns the key frames reached, in order.
inline std::vector<std::string> playToEnd(facsimile::stream::Player& player,
                                          facsimile::stream::ManualClock& clock,
                                          facsimile::stream::Clock::duration step) {
    std::vector<std::string> reached;
    const auto deadline = SteadyClock::now() + kTimeout;
    while (!player.finished()) {
        REQUIRE_MESSAGE(SteadyClock::now() < deadline, "the player did not finish in time");
        clock.advance(step);
        const facsimile::stream::PlaybackFrame& frame = player.update();
        reached.insert(reached.end(), frame.reached.begin(), frame.reached.end());
        if (frame.current_frame_state == 0 && frame.reached.empty())
            std::this_thread::sleep_for(1ms);  // waiting for the network
    }
    return reached;
}

/// The same in steps of 5 ms; returns how many key frames were reached.
inline std::size_t playToEnd(facsimile::stream::Player& player,
                             facsimile::stream::ManualClock& clock) {
    return playToEnd(player, clock, 5ms).size();
}

/// True when any log entry of the snapshot contains `text`.
inline bool logged(const facsimile::stream::PlayerSnapshot& snapshot, std::string_view text) {
    return std::any_of(snapshot.log.begin(), snapshot.log.end(),
                       [&](const facsimile::stream::LogEntry& entry) {
                           return entry.text.find(text) != std::string::npos;
                       });
}

/// A bare TCP peer like `nc`: reads and writes bytes with deadlines, nothing else.
class RawPeer {
  public:
    static std::unique_ptr<RawPeer> connect(std::uint16_t port) {
        auto peer = std::make_unique<RawPeer>();
        peer->socket_.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
        peer->socket_.non_blocking(true);
        return peer;
    }

    /// Writes every byte (waiting while the peer's buffers are full); false when the peer has
    /// closed or `limit` passed first.
    bool send(std::string_view bytes, std::chrono::milliseconds limit = kTimeout) {
        const auto deadline = SteadyClock::now() + limit;
        while (!bytes.empty()) {
            asio::error_code ec;
            const std::size_t n = socket_.write_some(asio::buffer(bytes.data(), bytes.size()), ec);
            if (ec == asio::error::would_block) {
                if (SteadyClock::now() > deadline) return false;
                std::this_thread::sleep_for(1ms);
                continue;
            }
            if (ec) return false;
            bytes.remove_prefix(n);
        }
        return true;
    }

    /// Everything that arrives within `duration` (less if the peer closes).
    std::string readFor(std::chrono::milliseconds duration) {
        const auto deadline = SteadyClock::now() + duration;
        while (SteadyClock::now() < deadline && !eof_) poll();
        return take(buffered_.size());
    }

    /// Bytes up to and including the first '}', or "" after kTimeout or the peer's close.
    std::string readPacket() {
        const auto deadline = SteadyClock::now() + kTimeout;
        while (buffered_.find('}') == std::string::npos) {
            if (eof_ || SteadyClock::now() > deadline) return "";
            poll();
        }
        return take(buffered_.find('}') + 1);
    }

    /// True when the other side closes within kTimeout (bytes before the close are discarded).
    bool waitForClose() {
        bool closed = false;
        readUntilClose(closed);
        return closed;
    }

    /// As a paper client: acknowledges every data packet until {-2} (not an extension's accept);
    /// returns everything read, {-2} included, or what came then "<no end>".
    std::string readToEnd() {
        std::string all;
        while (true) {
            const std::string packet = readPacket();
            if (packet.empty()) return all + "<no end>";
            all += packet;
            if (packet == "{-2}") return all;
            if (packet[1] != '=' && !send("{1}")) return all + "<no end>";
        }
    }

    tcp::socket& socket() { return socket_; }

    /// Everything until the peer closes; "" and false in `closed` after kTimeout.
    std::string readUntilClose(bool& closed) {
        const auto deadline = SteadyClock::now() + kTimeout;
        while (!eof_ && SteadyClock::now() < deadline) poll();
        closed = eof_;
        return take(buffered_.size());
    }

    /// Closes at once with a reset (SO_LINGER 0), as a crashed host's kernel would.
    void reset() {
        ::linger option{1, 0};
        ::setsockopt(socket_.native_handle(), SOL_SOCKET, SO_LINGER, &option, sizeof option);
        asio::error_code ignored;
        socket_.close(ignored);
    }
    /// Closes normally (FIN).
    void close() {
        asio::error_code ignored;
        socket_.shutdown(tcp::socket::shutdown_both, ignored);
        socket_.close(ignored);
    }

  private:
    void poll() {
        char chunk[4096];
        asio::error_code ec;
        const std::size_t n = socket_.read_some(asio::buffer(chunk), ec);
        if (ec == asio::error::would_block) {
            std::this_thread::sleep_for(1ms);
        } else if (ec) {
            eof_ = true;
        } else {
            buffered_.append(chunk, n);
        }
    }

    std::string take(std::size_t n) {
        std::string out = buffered_.substr(0, n);
        buffered_.erase(0, n);
        return out;
    }

    asio::io_context io_;
    tcp::socket socket_{io_};
    std::string buffered_;
    bool eof_ = false;

    friend class RawListener;
};

/// A bare TCP listener on a free loopback port, to play a misbehaving server.
class RawListener {
  public:
    RawListener() {
        acceptor_.open(tcp::v4());
        acceptor_.bind(tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
        acceptor_.listen();
        acceptor_.non_blocking(true);
    }
    std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

    std::unique_ptr<RawPeer> accept() {
        auto peer = std::make_unique<RawPeer>();
        const auto deadline = SteadyClock::now() + kTimeout;
        while (true) {
            asio::error_code ec;
            acceptor_.accept(peer->socket_, ec);
            if (!ec) break;
            REQUIRE_MESSAGE(ec == asio::error::would_block, "accept failed: " << ec.message());
            REQUIRE_MESSAGE(SteadyClock::now() < deadline, "no client connected");
            std::this_thread::sleep_for(1ms);
        }
        peer->socket_.non_blocking(true);
        return peer;
    }

  private:
    asio::io_context io_;
    tcp::acceptor acceptor_{io_};
};

}  // namespace net_fixture
