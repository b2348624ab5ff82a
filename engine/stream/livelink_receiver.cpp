#include "stream/livelink_receiver.hpp"

#include <array>
#include <asio.hpp>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <optional>

#include "stream/livelink.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

struct LiveLinkReceiver::Impl {
    Impl(LiveLinkReceiver& owner_in, HostPort listen_in, ArkitMapping mapping_in,
         CalibratedFilter filter_in, IngestLog log_in)
        : owner(owner_in),
          listen(std::move(listen_in)),
          mapping(std::move(mapping_in)),
          filter(std::move(filter_in)),
          log(std::move(log_in)) {}

    void receive() {
        socket.async_receive_from(asio::buffer(buffer), sender,
                                  [this](const asio::error_code& error, std::size_t bytes) {
                                      if (error == asio::error::operation_aborted) return;
                                      if (!error) take(bytes);
                                      receive();
                                  });
    }

    void say(const std::string& line) {
        if (log) log(line);
    }

    void take(std::size_t bytes) {
        ++owner.counters_.received;
        if (recording) {
            const auto now = std::chrono::steady_clock::now();
            if (!first_datagram) first_datagram = now;
            writeLiveLinkRecord(*recording,
                                std::chrono::duration<double>(now - *first_datagram).count(),
                                std::span<const std::uint8_t>(buffer.data(), bytes));
            recording->flush();  // a recording is worth what reached the disk when serve ends
        }
        const std::string from = formatHostPort(sender.address().to_string(), sender.port());
        const LiveLinkPacket packet =
            decodeLiveLink(std::span<const std::uint8_t>(buffer.data(), bytes));
        switch (packet.kind) {
            case LiveLinkPacket::Kind::Malformed: {
                const std::uint64_t count = ++owner.counters_.malformed;
                if (count <= kMaxLoggedTrackerProblems)
                    say("live link: datagram from " + from + " refused: " + packet.problem +
                        (count == kMaxLoggedTrackerProblems
                             ? " (further refused datagrams are only counted)"
                             : ""));
                return;
            }
            case LiveLinkPacket::Kind::NoFace:
                ++owner.counters_.no_face;
                if (!holding) say("live link: " + from + " sees no face: holding the last face");
                holding = true;
                return;
            case LiveLinkPacket::Kind::Face:
                break;
        }
        holding = false;
        if (from != last_sender) {
            say("live link: face from " + from + ", device '" + packet.frame.device_id +
                "', subject '" + packet.frame.subject + "', " +
                std::to_string(packet.frame.rate_numerator) + "/" +
                std::to_string(packet.frame.rate_denominator) + " fps");
            last_sender = from;
        }
        AuAccumulator aus;
        const auto& names = liveLinkCurveNames();
        for (std::size_t i = 0; i < kLiveLinkCurveCount; ++i)
            addCurve(mapping, names[i], packet.frame.curves[i], aus);
        const auto now = std::chrono::steady_clock::now();
        if (!first_face) first_face = now;
        const double seconds = std::chrono::duration<double>(now - *first_face).count();
        owner.feed_->push(ingestPacket(aus.expression(), filter, log, "live link"), seconds,
                          static_cast<int>(owner.counters_.faces + 1));
        ++owner.counters_.faces;
    }

    LiveLinkReceiver& owner;
    const HostPort listen;
    const ArkitMapping mapping;
    CalibratedFilter filter;  ///< receiving thread only
    const IngestLog log;

    asio::io_context io;
    asio::ip::udp::socket socket{io};
    asio::ip::udp::endpoint sender;  ///< receiving thread only, like the fields below
    // Room for any UDP datagram, so an oversized one is seen whole and refused, not cut.
    std::array<std::uint8_t, 65536> buffer{};
    bool holding = false;
    std::string last_sender;
    std::optional<std::chrono::steady_clock::time_point> first_face;
    std::unique_ptr<std::ofstream> recording;  ///< set before start(); then the receiving thread's
    std::optional<std::chrono::steady_clock::time_point> first_datagram;

    std::thread thread;
    std::atomic<int> bound_port{0};
    bool stopped = false;  ///< owner thread only
};

LiveLinkReceiver::LiveLinkReceiver(HostPort listen, ArkitMapping mapping, CalibratedFilter filter,
                                   IngestLog log)
    : feed_(std::make_shared<LiveFeed>("livelink://" + formatHostPort(listen.host, listen.port))) {
    impl_ = std::make_unique<Impl>(*this, std::move(listen), std::move(mapping), std::move(filter),
                                   std::move(log));
}

LiveLinkReceiver::~LiveLinkReceiver() {
    stop();
}

void LiveLinkReceiver::recordTo(const std::filesystem::path& path) {
    auto file = std::make_unique<std::ofstream>(path, std::ios::binary | std::ios::trunc);
    if (!*file)
        throw SourceError("--record " + path.string() +
                          ": cannot create it: " + std::strerror(errno));
    file->write(kLiveLinkRecordingMagic.data(),
                static_cast<std::streamsize>(kLiveLinkRecordingMagic.size()));
    impl_->recording = std::move(file);
}

void LiveLinkReceiver::start() {
    Impl& impl = *impl_;
    const std::string where = "udp " + formatHostPort(impl.listen.host, impl.listen.port);
    try {
        asio::ip::udp::resolver resolver(impl.io);
        const asio::ip::udp::endpoint endpoint =
            resolver.resolve(impl.listen.host, std::to_string(impl.listen.port))->endpoint();
        impl.socket.open(endpoint.protocol());
        impl.socket.bind(endpoint);
        impl.bound_port = impl.socket.local_endpoint().port();
    } catch (const std::system_error& error) {
        throw SourceError("cannot listen for Live Link Face on " + where + ": " +
                          error.code().message());
    }
    impl.receive();
    impl.thread = std::thread([&impl] { impl.io.run(); });
}

void LiveLinkReceiver::stop() {
    Impl& impl = *impl_;
    if (impl.stopped) return;
    impl.stopped = true;
    impl.io.stop();
    if (impl.thread.joinable()) impl.thread.join();
    feed_->finish();
}

std::string LiveLinkReceiver::describe() const {
    return "Live Link Face on udp " + formatHostPort(impl_->listen.host, port());
}

int LiveLinkReceiver::port() const {
    return impl_->bound_port;
}

}  // namespace facsimile::stream
