// Glass to glass over loopback (issue #16): a real Server paces the clip and encodes it per mode;
// one client offers the mode, acknowledges like the player, and notes when everything arrived.

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <chrono>
#include <mutex>
#include <stdexcept>

#include "bench/measurements.hpp"
#include "stream/playback_model.hpp"
#include "stream/protocol.hpp"
#include "stream/server.hpp"

namespace facsimile::bench {
namespace {

using Steady = std::chrono::steady_clock;
using asio::ip::tcp;

/// Slack on top of the clip's duration before the run is declared stuck.
constexpr auto kGlassGrace = std::chrono::seconds(30);

double secondsSince(Steady::time_point origin, Steady::time_point at) {
    return std::chrono::duration<double>(at - origin).count();
}

/// The client: reads, notes arrivals, and acknowledges every data packet of a read in one write,
/// as soon as it is parsed.
class GlassClient {
  public:
    GlassClient(asio::io_context& io, Steady::time_point origin, const GlassOptions& options)
        : io_(io), socket_(io), ack_timer_(io), origin_(origin), options_(options) {}

    void run(std::uint16_t port, const std::string& hello, Steady::duration limit) {
        socket_.async_connect({asio::ip::make_address("127.0.0.1"), port},
                              [this, hello](asio::error_code ec) {
                                  if (ec) return finish("cannot connect: " + ec.message());
                                  socket_.set_option(tcp::no_delay(true));
                                  if (!hello.empty()) queue(hello);
                                  read();
                              });
        asio::steady_timer deadline(io_, limit);
        deadline.async_wait([this](asio::error_code ec) {
            if (ec) return;
            problem_ = "the run did not finish in time";
            io_.stop();
        });
        io_.run();
        if (!problem_.empty()) throw std::runtime_error("glass to glass: " + problem_);
    }

    std::vector<stream::Arrival> arrivals;
    std::size_t bytes_down = 0;
    std::size_t bytes_up = 0;
    std::size_t acks = 0;
    std::size_t data_packets = 0;
    std::optional<TcpSegments> segments;

  private:
    void read() {
        socket_.async_read_some(asio::buffer(buffer_), [this](asio::error_code ec, std::size_t n) {
            if (ec) return finish("the connection ended before {-2}: " + ec.message());
            const double now = secondsSince(origin_, Steady::now());
            bytes_down += n;
            std::vector<stream::WireEvent> events;
            assembler_.feed(std::string_view(buffer_.data(), n), events);
            bool ended = false;
            for (stream::WireEvent& event : events) {
                if (event.isPacket()) {
                    ++data_packets;
                    ++acks_owed_;
                }
                if (event.kind == stream::WireEvent::Kind::Control) ended = true;
                arrivals.push_back({std::move(event), now});
            }
            if (acks_owed_ >= static_cast<std::size_t>(options_.ack_every)) {
                acknowledge();
            } else if (acks_owed_ > 0 && !ack_timer_armed_) {
                ack_timer_armed_ = true;
                ack_timer_.expires_after(std::chrono::duration_cast<Steady::duration>(
                    std::chrono::duration<double>(options_.ack_delay_seconds)));
                ack_timer_.async_wait([this](asio::error_code ec) {
                    ack_timer_armed_ = false;
                    if (!ec) acknowledge();
                });
            }
            if (ended) return finish("");
            read();
        });
    }

    /// Everything owed, in one write.
    void acknowledge() {
        for (; acks_owed_ > 0; --acks_owed_) {
            due_ += stream::controlPacket(stream::ControlCode::Ack);
            ++acks;
        }
        flush();
    }

    void queue(const std::string& bytes) {
        due_ += bytes;
        flush();
    }

    void flush() {
        if (!writing_.empty() || due_.empty() || done_) return;
        writing_.swap(due_);
        bytes_up += writing_.size();
        asio::async_write(socket_, asio::buffer(writing_),
                          [this](asio::error_code ec, std::size_t) {
                              writing_.clear();
                              if (ec) return finish("cannot write: " + ec.message());
                              flush();
                          });
    }

    void finish(const std::string& problem) {
        if (done_) return;
        done_ = true;
        problem_ = problem;
        // The segment counts before the close: its FIN exchange is not part of the stream.
        segments = tcpSegments(socket_.native_handle());
        asio::error_code ignored;
        ack_timer_.cancel();
        socket_.close(ignored);
        io_.stop();
    }

    asio::io_context& io_;
    tcp::socket socket_;
    asio::steady_timer ack_timer_;
    Steady::time_point origin_;
    const GlassOptions& options_;
    std::size_t acks_owed_ = 0;
    bool ack_timer_armed_ = false;
    stream::PacketAssembler assembler_{stream::Sender::Server};
    std::array<char, 4096> buffer_{};
    std::string due_;
    std::string writing_;
    std::string problem_;
    bool done_ = false;
};

}  // namespace

double GlassReport::payloadBitsPerSecond() const {
    return duration_seconds > 0.0 ? 8.0 * static_cast<double>(bytes_down) / duration_seconds : 0.0;
}

std::optional<double> GlassReport::wireBitsPerSecond() const {
    if (!segments || !(duration_seconds > 0.0)) return std::nullopt;
    const double headers =
        options.header_bytes * static_cast<double>(segments->sent + segments->received);
    return 8.0 * (static_cast<double>(bytes_down + bytes_up) + headers) / duration_seconds;
}

GlassReport measureGlassToGlass(const stream::StreamSource& clip, const GlassOptions& options) {
    if (!clip.timed || clip.frames.size() < 2)
        throw std::invalid_argument(clip.origin +
                                    ": glass to glass needs a timed clip of two frames or more");
    const stream::AuTrack track = stream::trackOf(clip, stream::frameTimes(clip, std::nullopt));
    stream::ServerSettings settings;
    settings.host = "127.0.0.1";
    settings.port = 0;
    settings.window = options.window;
    settings.encoding = options.encoding;
    settings.coalesce_seconds = options.coalesce_seconds;
    stream::Server server(clip, settings);
    std::mutex mutex;
    std::optional<Steady::time_point> first_sent;
    server.setSendObserver([&](std::uint64_t, std::uint64_t number, Steady::time_point at) {
        std::lock_guard lock(mutex);
        if (number == 1) first_sent = at;
    });
    server.start();
    const Steady::time_point origin = Steady::now();
    asio::io_context io;
    GlassClient client(io, origin, options);
    const std::string hello = options.encoding.mode == stream::StreamMode::Full
                                  ? std::string()
                                  : stream::helloPacket({options.encoding.mode});
    client.run(server.port(), hello,
               kGlassGrace + std::chrono::duration_cast<Steady::duration>(
                                 std::chrono::duration<double>(track.durationSeconds())));
    server.stop();

    GlassReport report;
    report.options = options;
    report.duration_seconds = track.durationSeconds();
    report.bytes_down = client.bytes_down;
    report.bytes_up = client.bytes_up;
    report.acks = client.acks;
    report.packets_down = client.data_packets;
    report.segments = client.segments;
    std::optional<Steady::time_point> zero;
    {
        std::lock_guard lock(mutex);
        zero = first_sent;
    }
    if (!zero) throw std::runtime_error("glass to glass: the server sent no data packet");
    const auto paper_duration = std::chrono::round<stream::Clock::duration>(
        std::chrono::duration<double>(track.frameInterval()));
    const stream::Playback playback =
        stream::measurePlayback(track, client.arrivals, secondsSince(origin, *zero), paper_duration,
                                options.encoding.tolerance);
    report.latency = playback.latency;
    report.fidelity = playback.fidelity;
    report.aligned_delay_seconds = playback.aligned_delay_seconds;
    return report;
}

}  // namespace facsimile::bench
