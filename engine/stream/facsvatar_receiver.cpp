#include "stream/facsvatar_receiver.hpp"

#include <chrono>
#include <optional>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "stream/facsvatar.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

/// How often the receiving thread looks up from its socket for stop(): a bound on how long a stop
/// takes, not a pace of any kind.
constexpr auto kFacsvatarStopCheck = std::chrono::milliseconds(50);

struct FacsvatarReceiver::Impl {
    zmq::context_t context{1};
    zmq::socket_t socket{context, zmq::socket_type::sub};
};

FacsvatarReceiver::FacsvatarReceiver(std::string endpoint, std::string topic,
                                     CalibratedFilter filter, IngestLog log)
    : endpoint_(std::move(endpoint)),
      topic_(std::move(topic)),
      filter_(std::move(filter)),
      log_(std::move(log)),
      feed_(std::make_shared<LiveFeed>("facsvatar " + endpoint_)),
      impl_(std::make_unique<Impl>()) {}

FacsvatarReceiver::~FacsvatarReceiver() {
    stop();
}

void FacsvatarReceiver::start() {
    try {
        impl_->socket.set(zmq::sockopt::maxmsgsize,
                          static_cast<std::int64_t>(kMaxFacsvatarMessageBytes));
        impl_->socket.set(zmq::sockopt::linger, 0);
        impl_->socket.set(zmq::sockopt::subscribe, topic_);
        impl_->socket.connect(endpoint_);
    } catch (const zmq::error_t& error) {
        throw SourceError("cannot subscribe to FACSvatar at " + endpoint_ + ": " + error.what());
    }
    thread_ = std::thread([this] { run(); });
}

void FacsvatarReceiver::stop() {
    if (stopped_) return;
    stopped_ = true;
    stopping_ = true;
    if (thread_.joinable()) thread_.join();
    impl_->socket.close();
    feed_->finish();
}

std::string FacsvatarReceiver::describe() const {
    return "FACSvatar at " + endpoint_ + (topic_.empty() ? "" : ", topic '" + topic_ + "'");
}

void FacsvatarReceiver::run() {
    std::optional<std::chrono::steady_clock::time_point> first;
    bool holding = false;
    auto say = [this](const std::string& line) {
        if (log_) log_(line);
    };
    while (!stopping_) {
        zmq::pollitem_t item{impl_->socket.handle(), 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, kFacsvatarStopCheck) == 0) continue;
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(impl_->socket, std::back_inserter(parts),
                                 zmq::recv_flags::dontwait))
            continue;
        ++counters_.received;
        std::vector<std::string> frames;
        for (const zmq::message_t& part : parts) frames.push_back(part.to_string());
        FacsvatarMessage message;
        try {
            message = decodeFacsvatar(frames);
        } catch (const FacsvatarError& error) {
            const std::uint64_t count = ++counters_.malformed;
            if (count <= kMaxLoggedTrackerProblems)
                say("facsvatar: message on '" + (frames.empty() ? "" : frames[0]) +
                    "' refused: " + error.what() +
                    (count == kMaxLoggedTrackerProblems
                         ? " (further refused messages are only counted)"
                         : ""));
            continue;
        }
        switch (message.kind) {
            case FacsvatarMessage::Kind::End:
                ++ended_;
                say("facsvatar: '" + message.topic + "' ended its stream; still subscribed");
                continue;
            case FacsvatarMessage::Kind::LowConfidence:
                ++counters_.no_face;
                if (!holding) say("facsvatar: low confidence: holding the last face");
                holding = true;
                continue;
            case FacsvatarMessage::Kind::Face:
                break;
        }
        holding = false;
        const auto now = std::chrono::steady_clock::now();
        if (!first) first = now;
        feed_->push(ingestPacket(std::move(message.expression), filter_, log_, "facsvatar"),
                    std::chrono::duration<double>(now - *first).count(),
                    static_cast<int>(counters_.faces + 1));
        ++counters_.faces;
    }
}

}  // namespace facsimile::stream
