#include "stream/nats_publisher.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "facs/notation.hpp"
#include "stream/extension.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

namespace {

/// 16 hex digits, new every run: a subscriber tells a restarted publisher from a repeat.
std::string newPublisherId() {
    std::random_device entropy;
    const std::uint64_t value = (static_cast<std::uint64_t>(entropy()) << 32) ^ entropy();
    static const char digits[] = "0123456789abcdef";
    std::string id(16, '0');
    for (int i = 0; i < 16; ++i) id[static_cast<std::size_t>(i)] = digits[(value >> (4 * i)) & 15];
    return id;
}

/// The AUs of a timed packet "{@t,...}" as the publisher itself wrote it.
ExtensionPacket timedOf(const std::string& packet) {
    return parseExtensionBody(std::string_view(packet).substr(1, packet.size() - 2));
}

}  // namespace

NatsPublisher::NatsPublisher(std::shared_ptr<FrameSource> source, NatsAddress address,
                             NatsPublisherSettings settings, LogSink sink)
    : source_(std::move(source)),
      address_(std::move(address)),
      settings_(std::move(settings)),
      id_(newPublisherId()),
      sink_(std::move(sink)) {
    if (!std::isfinite(settings_.key_interval_seconds) || settings_.key_interval_seconds <= 0.0 ||
        settings_.key_interval_seconds > NatsPublisherSettings::kMaxKeyIntervalSeconds)
        throw std::invalid_argument(
            "key interval " + shortestNumber(settings_.key_interval_seconds) + " is outside (0, " +
            shortestNumber(NatsPublisherSettings::kMaxKeyIntervalSeconds) + "] seconds");
    // Subscribers apply deltas as changes; live frames mean samples to predict from.
    if (settings_.encoding.mode == StreamMode::Live)
        throw std::invalid_argument(
            "the live mode is for players connected to the server itself (its frames are "
            "predicted from); publish with full, changes or keyframes");
    if (settings_.encoding.mode != StreamMode::Full)
        if (const std::vector<ServerProblem> problems = validate(settings_.encoding);
            !problems.empty())
            throw std::invalid_argument(describeProblems(problems));
    if (!source_->timed() && !settings_.rate_hz)
        throw std::invalid_argument("publishing " + source_->origin() +
                                    " needs a pace: it is a script, so give a rate");
    if (const std::string problem = subjectProblem(address_.subject); !problem.empty())
        throw std::invalid_argument("subject '" + address_.subject + "': " + problem);
}

NatsPublisher::~NatsPublisher() {
    stop();
}

void NatsPublisher::start() {
    if (connection_) throw std::logic_error("NatsPublisher::start() called twice");
    connection_ = std::make_unique<NatsConnection>(address_, settings_.connection, sink_);
    log("publishing on " + formatNatsAddress(address_) + " as " + id_ + " (connected to " +
        connection_->connectedUrl() + ")");
    thread_ = std::thread([this] { run(); });
}

void NatsPublisher::stop() {
    {
        std::lock_guard lock(stop_mutex_);
        stop_requested_ = true;
    }
    stop_signal_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (connection_) {
        try {
            connection_->flush(std::chrono::milliseconds(1000));
        } catch (const NatsError&) {
            // Closing anyway: what could not be flushed is lost with the connection.
        }
    }
    connection_.reset();
}

bool NatsPublisher::waitUntil(std::chrono::steady_clock::time_point due) {
    std::unique_lock lock(stop_mutex_);
    return !stop_signal_.wait_until(lock, due, [this] { return stop_requested_; });
}

void NatsPublisher::log(const std::string& line) {
    if (sink_) sink_(line);
}

void NatsPublisher::send(const NatsMessage& message) {
    connection_->publish(formatNatsMessage(message));
    published_.fetch_add(1);
    if (message.type == NatsMessage::Type::Key) keys_.fetch_add(1);
}

void NatsPublisher::run() {
    const bool deltas = settings_.encoding.mode != StreamMode::Full;
    std::unique_ptr<StreamEncoder> encoder;
    StreamDecoder holds(Clock::duration::zero());  // the set our deltas have built
    if (deltas) {
        encoder = makeEncoder(settings_.encoding);
        encoder->start({}, std::nullopt);
        ExtensionPacket accept;
        accept.type = ExtensionPacket::Type::Accept;
        accept.mode = settings_.encoding.mode;
        holds.accept(accept);
    }
    std::optional<double> last_delta_seconds;
    std::optional<double> last_key_seconds;
    std::vector<std::string> out;
    auto message = [&](NatsMessage::Type type) {
        NatsMessage m;
        m.publisher = id_;
        m.sequence = ++sequence_;
        m.type = type;
        return m;
    };
    // The encoder's packets for this frame: as deltas, or, when a key is due (the first, then
    // every key interval of source time), as one key of the set they build, in their place.
    auto publishDeltas = [&](std::optional<double> now_seconds) {
        if (out.empty()) return;
        for (const std::string& packet : out)
            last_delta_seconds = holds.timed(timedOf(packet)).seconds;
        const bool key_due =
            now_seconds && (!last_key_seconds ||
                            *now_seconds - *last_key_seconds >= settings_.key_interval_seconds);
        if (key_due && last_delta_seconds) {
            NatsMessage key = message(NatsMessage::Type::Key);
            key.seconds = *last_delta_seconds;
            key.packet = facs::formatPacket(facs::Expression{holds.holds()});
            send(key);
            last_key_seconds = now_seconds;
        } else {
            for (const std::string& packet : out) {
                NatsMessage delta = message(NatsMessage::Type::Delta);
                delta.packet = packet;
                send(delta);
            }
        }
        out.clear();
    };

    try {
        std::unique_ptr<FrameCursor> cursor = source_->open();
        const auto start = std::chrono::steady_clock::now();
        std::optional<double> first_seconds;
        std::uint64_t index = 0;   // frames taken, over every pass (for a rate)
        std::size_t in_pass = 0;   // frames taken in this pass
        double pass_offset = 0.0;  // source time of the passes before this one
        double pass_first = 0.0, pass_last = 0.0;
        while (true) {
            SourceFrame frame;
            const FrameCursor::Status status = cursor->next(frame);
            if (status == FrameCursor::Status::NotYet) {
                if (!waitUntil(std::chrono::steady_clock::now() + kLivePollInterval)) return;
                continue;
            }
            if (status == FrameCursor::Status::End) {
                if (settings_.loop && in_pass > 0) {
                    const double span = pass_last - pass_first;
                    pass_offset +=
                        span + (in_pass > 1 ? span / static_cast<double>(in_pass - 1) : 0.04);
                    in_pass = 0;
                    cursor = source_->open();
                    continue;
                }
                if (encoder) {
                    encoder->finish(out);
                    publishDeltas(std::nullopt);
                }
                send(message(NatsMessage::Type::End));
                connection_->flush(std::chrono::milliseconds(2000));
                finished_.store(true);
                log("end of the stream on " + address_.subject + " after " +
                    std::to_string(published_.load()) + " messages");
                return;
            }
            if (in_pass == 0) pass_first = frame.seconds;
            pass_last = frame.seconds;
            ++in_pass;
            const double seconds = settings_.rate_hz
                                       ? static_cast<double>(index) / *settings_.rate_hz
                                       : frame.seconds + pass_offset;
            ++index;
            if (!first_seconds) first_seconds = seconds;
            const auto due =
                start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(seconds - *first_seconds));
            if (!waitUntil(due)) return;
            if (!deltas) {
                NatsMessage key = message(NatsMessage::Type::Key);
                key.seconds = seconds;
                key.packet = frame.packet;
                send(key);
                continue;
            }
            std::vector<facs::AuActivation> aus;
            try {
                aus = facs::parseExpression(frame.packet).units;
            } catch (const facs::NotationError& error) {
                log(source_->origin() + ":" + std::to_string(frame.line) + ": packet '" +
                    frame.packet + "' is not an AU set: " + error.reason() + "; skipped");
                continue;
            }
            encoder->push(seconds, aus, out);
            publishDeltas(seconds);
        }
    } catch (const std::exception& error) {
        log("publishing on " + address_.subject + " stopped: " + error.what());
    }
}

}  // namespace facsimile::stream
