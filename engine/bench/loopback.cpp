#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <chrono>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "bench/measurements.hpp"
#include "face/data_paths.hpp"
#include "face/rig.hpp"
#include "facs/channel_set.hpp"
#include "facs/shipped_data.hpp"
#include "stream/nats_publisher.hpp"
#include "stream/nats_relay.hpp"
#include "stream/protocol.hpp"
#include "stream/server.hpp"

namespace facsimile::bench {
namespace {

using Steady = std::chrono::steady_clock;
using asio::ip::tcp;

/// Slack on top of a run's expected duration before it is declared stuck.
constexpr auto kGrace = std::chrono::seconds(30);

double seconds(Steady::duration d) {
    return std::chrono::duration<double>(d).count();
}

/// The value at fraction `p` (0..1) of the sorted values, nearest rank.
double percentile(std::vector<double> values, double p) {
    if (values.empty()) return 0.0;
    const auto rank = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5);
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank),
                     values.end());
    return values[rank];
}

double threadCpuNow() {
    timespec spent{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &spent);
    return static_cast<double>(spent.tv_sec) + static_cast<double>(spent.tv_nsec) * 1e-9;
}

stream::StreamSource scriptOf(const std::vector<std::string>& packets) {
    stream::StreamSource source;
    source.origin = "benchmark packets";
    for (std::size_t i = 0; i < packets.size(); ++i)
        source.frames.push_back({packets[i], 0.0, static_cast<int>(i + 1)});
    return source;
}

stream::ServerSettings loopbackSettings(int window) {
    stream::ServerSettings settings;
    settings.host = "127.0.0.1";
    settings.port = 0;
    settings.window = window;
    return settings;
}

stream::PlayerSettings playerSettings(std::uint16_t port,
                                      const stream::PlayerResources& resources) {
    stream::PlayerSettings settings;
    settings.port = port;
    settings.speed_ms = 1;
    settings.use_rules = resources.rules.has_value();
    return settings;
}

/// Times indexed by packet number (1-based), written from one thread and read after it stopped.
class PacketTimes {
  public:
    explicit PacketTimes(std::size_t packets) : times_(packets + 1) {}
    void record(std::uint64_t number, Steady::time_point at) {
        std::lock_guard lock(mutex_);
        if (number < times_.size()) times_[number] = at;
        last_ = std::max(last_, at);
    }
    std::optional<Steady::time_point> at(std::size_t number) const {
        std::lock_guard lock(mutex_);
        if (number >= times_.size() || times_[number] == Steady::time_point{}) return std::nullopt;
        return times_[number];
    }
    Steady::time_point last() const {
        std::lock_guard lock(mutex_);
        return last_;
    }

  private:
    mutable std::mutex mutex_;
    std::vector<Steady::time_point> times_;
    Steady::time_point last_{};
};

void raiseOpenFileLimit(std::size_t needed) {
    rlimit limit{};
    if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
    if (limit.rlim_cur < limit.rlim_max) {
        limit.rlim_cur = limit.rlim_max;
        setrlimit(RLIMIT_NOFILE, &limit);
        getrlimit(RLIMIT_NOFILE, &limit);
    }
    if (limit.rlim_cur != RLIM_INFINITY && limit.rlim_cur < needed)
        throw std::runtime_error("the open-file limit is " + std::to_string(limit.rlim_cur) +
                                 ", and this run needs about " + std::to_string(needed) +
                                 " (raise it with ulimit -n)");
}

/// One fan-out client: a socket that acknowledges every packet and notes when each arrived.
struct FanClient {
    explicit FanClient(asio::io_context& io) : socket(io) {}
    tcp::socket socket;
    stream::PacketAssembler assembler{stream::Sender::Server};
    std::array<char, 4096> buffer{};
    std::vector<stream::WireEvent> events;
    std::vector<Steady::time_point> arrivals;
    std::string acks_due;
    std::string acks_writing;
    bool ended = false;
    bool done = false;
};

class FanPool {
  public:
    FanPool(int clients, std::uint16_t port, std::size_t frames)
        : endpoint_(asio::ip::make_address("127.0.0.1"), port), frames_(frames) {
        for (int i = 0; i < clients; ++i) clients_.push_back(std::make_unique<FanClient>(io_));
    }

    /// Connects every client at once and runs until all are done or `limit` passes.
    void run(Steady::duration limit) {
        start_ = Steady::now();
        for (auto& client : clients_) {
            FanClient* c = client.get();
            c->arrivals.reserve(frames_);
            c->socket.async_connect(endpoint_, [this, c](asio::error_code ec) {
                if (ec) return finish(*c);
                asio::error_code ignored;
                c->socket.set_option(tcp::no_delay(true), ignored);
                read(*c);
            });
        }
        asio::steady_timer deadline(io_, limit);
        deadline.async_wait([this](asio::error_code ec) {
            if (!ec) io_.stop();
        });
        io_.run();
        cpu_seconds_ = threadCpuNow();
    }

    const std::vector<std::unique_ptr<FanClient>>& clients() const { return clients_; }
    double cpuSeconds() const { return cpu_seconds_; }
    Steady::duration wall() const { return end_ - start_; }

  private:
    void read(FanClient& c) {
        c.socket.async_read_some(
            asio::buffer(c.buffer), [this, &c](asio::error_code ec, std::size_t n) {
                if (ec) return finish(c);
                const Steady::time_point now = Steady::now();
                c.events.clear();
                c.assembler.feed(std::string_view(c.buffer.data(), n), c.events);
                for (const stream::WireEvent& event : c.events) {
                    if (event.kind == stream::WireEvent::Kind::Data) {
                        c.arrivals.push_back(now);
                        c.acks_due += stream::controlPacket(stream::ControlCode::Ack);
                    } else if (event.kind == stream::WireEvent::Kind::Control) {
                        c.ended = true;
                    }
                }
                flush(c);
                if (c.ended) return finish(c);
                read(c);
            });
    }

    void flush(FanClient& c) {
        if (!c.acks_writing.empty() || c.acks_due.empty() || c.done) return;
        c.acks_writing.swap(c.acks_due);
        asio::async_write(c.socket, asio::buffer(c.acks_writing),
                          [this, &c](asio::error_code ec, std::size_t) {
                              c.acks_writing.clear();
                              if (ec) return finish(c);
                              flush(c);
                          });
    }

    void finish(FanClient& c) {
        if (c.done) return;
        c.done = true;
        asio::error_code ignored;
        c.socket.close(ignored);
        end_ = Steady::now();
        if (++finished_ == clients_.size()) io_.stop();
    }

    asio::io_context io_;
    tcp::endpoint endpoint_;
    std::size_t frames_;
    std::vector<std::unique_ptr<FanClient>> clients_;
    std::size_t finished_ = 0;
    Steady::time_point start_{};
    Steady::time_point end_{};
    double cpu_seconds_ = 0.0;
};

}  // namespace

stream::PlayerResources shippedPlayerResources() {
    const face::Rig rig = face::Rig::load(face::dataDirectory() / "face" / "rig.json");
    facs::ShippedData data = facs::ShippedData::load();
    stream::PlayerResources resources;
    resources.library = facs::AuLibrary::load(facs::defaultLibraryPath(), facs::fromRig(rig));
    resources.rules = std::move(data.rules);
    resources.names = std::move(data.expressions);
    return resources;
}

std::vector<std::string> benchmarkPackets(const stream::StreamSource* clip, std::size_t count) {
    std::vector<std::string> base;
    if (clip) {
        for (const stream::SourceFrame& frame : clip->frames) base.push_back(frame.packet);
    } else {
        const facs::ExpressionSet names = facs::ExpressionSet::load(facs::defaultExpressionsPath());
        for (const stream::SourceFrame& frame : stream::basicExpressionsSource(names).frames)
            base.push_back(frame.packet);
    }
    if (base.empty()) throw std::runtime_error("no packets to stream");
    std::vector<std::string> packets;
    for (std::size_t i = 0; i < count; ++i) packets.push_back(base[i % base.size()]);
    return packets;
}

LatencyReport measureLatency(const std::vector<std::string>& packets, double rate_hz, int window,
                             const stream::PlayerResources& resources) {
    stream::ServerSettings settings = loopbackSettings(window);
    settings.rate_hz = rate_hz;
    stream::Server server(scriptOf(packets), settings);
    PacketTimes sent(packets.size()), entered(packets.size());
    server.setSendObserver([&](std::uint64_t, std::uint64_t number, Steady::time_point at) {
        sent.record(number, at);
    });
    server.start();
    stream::SteadyClock clock;
    stream::Player player(playerSettings(server.port(), resources), resources, clock);
    player.setPlayoutObserver(
        [&](std::uint64_t number, Steady::time_point at) { entered.record(number, at); });
    player.start();
    const auto deadline =
        Steady::now() + kGrace +
        std::chrono::duration_cast<Steady::duration>(
            std::chrono::duration<double>(static_cast<double>(packets.size()) / rate_hz));
    while (!player.finished()) {
        if (Steady::now() > deadline) throw std::runtime_error("the latency run did not finish");
        player.update();
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    player.stop();
    server.stop();
    std::vector<double> latencies;
    for (std::size_t n = 1; n <= packets.size(); ++n) {
        const auto from = sent.at(n), to = entered.at(n);
        if (from && to) latencies.push_back(seconds(*to - *from) * 1e6);
    }
    LatencyReport report;
    report.window = window;
    report.rate_hz = rate_hz;
    report.samples = latencies.size();
    if (latencies.empty()) return report;
    report.p50_us = percentile(latencies, 0.50);
    report.p99_us = percentile(latencies, 0.99);
    report.max_us = *std::max_element(latencies.begin(), latencies.end());
    double sum = 0.0;
    for (double value : latencies) sum += value;
    report.mean_us = sum / static_cast<double>(latencies.size());
    return report;
}

ThroughputReport measureThroughput(const std::vector<std::string>& packets, int window,
                                   bool with_player, const stream::PlayerResources& resources) {
    stream::Server server(scriptOf(packets), loopbackSettings(window));
    PacketTimes sent(packets.size());
    server.setSendObserver([&](std::uint64_t, std::uint64_t number, Steady::time_point at) {
        sent.record(number, at);
    });
    server.start();
    const auto deadline = Steady::now() + kGrace;
    ThroughputReport report;
    report.window = window;
    report.player = with_player;
    Steady::time_point last{};
    if (with_player) {
        // Playback follows a manual clock that jumps a second per update: every key frame plays
        // at once, so the figure is the network's, the reader's and evaluation's.
        stream::ManualClock clock;
        stream::PlayerSettings settings = playerSettings(server.port(), resources);
        settings.buffer_size = 1000;
        settings.player_buffer_size = 1000;
        stream::Player player(settings, resources, clock);
        PacketTimes entered(packets.size());
        player.setPlayoutObserver(
            [&](std::uint64_t number, Steady::time_point at) { entered.record(number, at); });
        player.start();
        std::uint64_t seen = 0;
        while (!player.finished()) {
            if (Steady::now() > deadline)
                throw std::runtime_error("the throughput run did not finish");
            clock.advance(std::chrono::seconds(1));
            player.update();
            seen = player.waitForChange(seen, std::chrono::milliseconds(2));
        }
        report.packets = player.snapshot().counters.packets_received;
        last = entered.last();
    } else {
        asio::io_context io;
        tcp::socket socket(io);
        socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
        socket.set_option(tcp::no_delay(true));
        stream::PacketAssembler assembler(stream::Sender::Server);
        std::array<char, 8192> buffer{};
        std::vector<stream::WireEvent> events;
        bool ended = false;
        while (!ended) {
            if (Steady::now() > deadline)
                throw std::runtime_error("the throughput run did not finish");
            asio::error_code ec;
            const std::size_t n = socket.read_some(asio::buffer(buffer), ec);
            if (ec)
                throw std::runtime_error("the throughput run lost its connection: " + ec.message());
            events.clear();
            assembler.feed(std::string_view(buffer.data(), n), events);
            std::string acks;
            for (const stream::WireEvent& event : events) {
                if (event.kind == stream::WireEvent::Kind::Data) {
                    ++report.packets;
                    last = Steady::now();
                    acks += stream::controlPacket(stream::ControlCode::Ack);
                } else if (event.kind == stream::WireEvent::Kind::Control) {
                    ended = true;
                }
            }
            if (!acks.empty()) asio::write(socket, asio::buffer(acks));
        }
    }
    server.stop();
    const std::optional<Steady::time_point> first = sent.at(1);
    if (!first || report.packets < 2)
        throw std::runtime_error("the throughput run received nothing");
    report.seconds = seconds(last - *first);
    report.packets_per_second = static_cast<double>(report.packets - 1) / report.seconds;
    return report;
}

double FanOutReport::serverCorePercent() const {
    return wall_seconds > 0 ? 100.0 * server_cpu_seconds / wall_seconds : 0.0;
}

double FanOutReport::serverCorePercentPerClient() const {
    return clients > 0 ? serverCorePercent() / clients : 0.0;
}

double FanOutReport::clientCorePercent() const {
    return wall_seconds > 0 ? 100.0 * client_cpu_seconds / wall_seconds : 0.0;
}

namespace {

/// Completed, kept-up, worst and p99 lag over every client of `pools`, into `report`.
void analyseLags(const std::vector<const FanPool*>& pools, const stream::StreamSource& source,
                 FanOutReport& report) {
    std::vector<double> lags;
    lags.reserve(static_cast<std::size_t>(report.clients) * report.frames);
    const double bound = report.frame_seconds + 1e-6;
    for (const FanPool* pool : pools) {
        for (const auto& client : pool->clients()) {
            const bool complete = client->ended && client->arrivals.size() == report.frames;
            // Arrival minus timestamp, from the client's own best-aligned packet: the server
            // never sends early, so that packet marks the schedule the client should have kept.
            std::vector<double> offsets;
            for (std::size_t k = 0; k < client->arrivals.size() && k < source.frames.size(); ++k)
                offsets.push_back(seconds(client->arrivals[k] - client->arrivals[0]) -
                                  (source.frames[k].seconds - source.frames[0].seconds));
            const double anchor =
                offsets.empty() ? 0.0 : *std::min_element(offsets.begin(), offsets.end());
            double worst = 0.0;
            for (double offset : offsets) {
                lags.push_back(offset - anchor);
                worst = std::max(worst, offset - anchor);
            }
            report.worst_lag_ms = std::max(report.worst_lag_ms, worst * 1e3);
            if (complete) ++report.completed;
            if (complete && worst <= bound) ++report.kept_up;
        }
    }
    report.p99_lag_ms = percentile(lags, 0.99) * 1e3;
}

}  // namespace

FanOutReport measureFanOut(const stream::StreamSource& clip, int clients, std::size_t frames,
                           int server_threads) {
    if (!clip.timed || clip.frames.size() < 2)
        throw std::invalid_argument(clip.origin +
                                    ": fan-out needs a timed clip of two frames or more");
    if (clients < 1) throw std::invalid_argument("fan-out needs at least one client");
    stream::StreamSource source = clip;
    if (frames >= 2 && frames < source.frames.size()) source.frames.resize(frames);
    raiseOpenFileLimit(2 * static_cast<std::size_t>(clients) + 64);

    FanOutReport report;
    report.clients = clients;
    report.server_threads = server_threads;
    report.frames = source.frames.size();
    report.frame_seconds = source.durationSeconds() / static_cast<double>(source.frames.size() - 1);
    stream::ServerSettings settings = loopbackSettings(1);
    settings.max_clients = std::max(settings.max_clients, clients);
    settings.threads = server_threads;
    stream::Server server(source, settings);
    server.start();
    FanPool pool(clients, server.port(), report.frames);
    std::thread runner([&] {
        pool.run(kGrace + std::chrono::duration_cast<Steady::duration>(
                              std::chrono::duration<double>(source.durationSeconds())));
    });
    runner.join();
    report.server_cpu_seconds = server.threadCpuSeconds();
    server.stop();
    report.client_cpu_seconds = pool.cpuSeconds();
    report.wall_seconds = seconds(pool.wall());

    analyseLags({&pool}, source, report);
    return report;
}

RelayFanOutReport measureRelayFanOut(const stream::StreamSource& clip,
                                     const stream::NatsAddress& publish_to,
                                     const std::vector<stream::NatsAddress>& relay_at,
                                     int clients_per_relay, std::size_t frames,
                                     int server_threads) {
    if (!clip.timed || clip.frames.size() < 2)
        throw std::invalid_argument(clip.origin +
                                    ": fan-out needs a timed clip of two frames or more");
    if (relay_at.empty() || clients_per_relay < 1)
        throw std::invalid_argument("relay fan-out needs a relay and a client");
    stream::StreamSource source = clip;
    if (frames >= 2 && frames < source.frames.size()) source.frames.resize(frames);
    const std::size_t clients = relay_at.size() * static_cast<std::size_t>(clients_per_relay);
    raiseOpenFileLimit(2 * clients + 64 * relay_at.size());

    RelayFanOutReport report;
    report.relays = static_cast<int>(relay_at.size());
    FanOutReport& fan = report.fan;
    fan.clients = static_cast<int>(clients);
    fan.server_threads = server_threads;
    fan.frames = source.frames.size();
    fan.frame_seconds = source.durationSeconds() / static_cast<double>(source.frames.size() - 1);

    std::vector<std::shared_ptr<stream::NatsRelaySource>> relays;
    std::vector<std::unique_ptr<stream::Server>> servers;
    for (const stream::NatsAddress& address : relay_at) {
        relays.push_back(
            std::make_shared<stream::NatsRelaySource>(address, stream::NatsRelaySettings{}));
        relays.back()->start();
        stream::ServerSettings settings = loopbackSettings(1);
        settings.max_clients = std::max(settings.max_clients, clients_per_relay);
        settings.threads = server_threads;
        servers.push_back(std::make_unique<stream::Server>(relays.back(), settings));
        servers.back()->start();
    }
    // Interest reaches the publisher's node a moment after each relay subscribes: probe until
    // every relay hears it (each counts the probe as not the stream's).
    {
        stream::NatsConnection probe(publish_to, {});
        const auto deadline = Steady::now() + kGrace;
        while (true) {
            probe.publish("probe");
            probe.flush(std::chrono::milliseconds(2000));
            bool all = true;
            for (const auto& relay : relays) all = all && relay->counters().invalid > 0;
            if (all) break;
            if (Steady::now() > deadline)
                throw std::runtime_error("the relays did not hear the publisher's node");
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    }
    std::vector<std::unique_ptr<FanPool>> pools;
    std::vector<std::thread> runners;
    const auto limit = kGrace + std::chrono::duration_cast<Steady::duration>(
                                    std::chrono::duration<double>(source.durationSeconds()));
    for (const auto& server : servers) {
        pools.push_back(std::make_unique<FanPool>(clients_per_relay, server->port(), fan.frames));
        FanPool* pool = pools.back().get();
        runners.emplace_back([pool, limit] { pool->run(limit); });
    }
    // Every client connected (and its cursor at the start) before the first frame.
    const auto connect_deadline = Steady::now() + kGrace;
    for (const auto& server : servers) {
        while (true) {
            const std::vector<stream::ClientStatus> statuses = server->clients();
            const auto connected = std::count_if(statuses.begin(), statuses.end(),
                                                 [](const auto& s) { return s.connected; });
            if (connected >= clients_per_relay) break;
            if (Steady::now() > connect_deadline)
                throw std::runtime_error("the relay fan-out clients did not all connect");
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    }
    stream::NatsPublisher publisher(std::make_shared<stream::RecordedSource>(source), publish_to,
                                    stream::NatsPublisherSettings{});
    publisher.start();
    for (std::thread& runner : runners) runner.join();
    publisher.stop();
    for (std::size_t i = 0; i < servers.size(); ++i) {
        fan.server_cpu_seconds += servers[i]->threadCpuSeconds();
        servers[i]->stop();
        report.missed += relays[i]->counters().missed;
    }
    std::vector<const FanPool*> views;
    Steady::duration wall{};
    for (const auto& pool : pools) {
        views.push_back(pool.get());
        fan.client_cpu_seconds += pool->cpuSeconds();
        wall = std::max(wall, pool->wall());
    }
    fan.wall_seconds = seconds(wall);
    analyseLags(views, source, fan);
    return report;
}

}  // namespace facsimile::bench
