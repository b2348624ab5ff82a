#include "stream/key_frame_source.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#include "facs/evaluate.hpp"
#include "stream/nats_reader.hpp"
#include "stream/nats_stream.hpp"
#include "stream/tcp_reader.hpp"

namespace facsimile::stream {

// ---- the registry: one line per kind of source -------------------------------------------------

namespace {
constexpr std::array kSourceKinds{
    KeyFrameSourceKind{"tcp", "the paper's plain-text AU protocol over TCP", &makeTcpReader},
    KeyFrameSourceKind{"nats", "a stream published on NATS (serve --publish), subscribed directly",
                       &makeNatsReader, true},
};
}  // namespace

std::span<const KeyFrameSourceKind> keyFrameSourceKinds() {
    return kSourceKinds;
}

const KeyFrameSourceKind* findKeyFrameSource(std::string_view scheme) {
    for (const KeyFrameSourceKind& kind : kSourceKinds)
        if (kind.scheme == scheme) return &kind;
    return nullptr;
}

std::string knownSchemes() {
    std::string text;
    for (const KeyFrameSourceKind& kind : kSourceKinds)
        text += (text.empty() ? "" : ", ") + std::string(kind.scheme);
    return text;
}

SourceAddress parseSourceAddress(std::string_view text, std::string_view default_host) {
    SourceAddress address;
    address.scheme = std::string(kSourceKinds.front().scheme);
    std::string_view rest = text;
    if (const std::size_t separator = text.find("://"); separator != std::string_view::npos) {
        address.scheme = std::string(text.substr(0, separator));
        rest = text.substr(separator + 3);
        if (!findKeyFrameSource(address.scheme))
            throw std::invalid_argument("'" + std::string(text) + "': unknown source scheme '" +
                                        address.scheme + "' (known: " + knownSchemes() + ")");
    }
    if (findKeyFrameSource(address.scheme)->takes_subject) {
        const NatsAddress nats = parseNatsAddress(text);
        address.host = nats.servers.front().host;
        address.port = nats.servers.front().port;
        address.more_servers.assign(nats.servers.begin() + 1, nats.servers.end());
        address.subject = nats.subject;
        return address;
    }
    const HostPort host_port = parseHostPort(rest, default_host);
    address.host = host_port.host;
    address.port = host_port.port;
    return address;
}

// ---- the handoff -------------------------------------------------------------------------------

bool KeyFrameHandoff::push(KeyFrame& frame) {
    std::lock_guard lock(mutex_);
    if (frames_.size() >= capacity_) return false;
    frames_.push_back(std::move(frame));
    return true;
}

std::optional<KeyFrame> KeyFrameHandoff::pop(bool& now_empty) {
    std::lock_guard lock(mutex_);
    now_empty = frames_.empty();
    if (frames_.empty()) return std::nullopt;
    KeyFrame frame = std::move(frames_.front());
    frames_.pop_front();
    now_empty = frames_.empty();
    return frame;
}

std::size_t KeyFrameHandoff::size() const {
    std::lock_guard lock(mutex_);
    return frames_.size();
}

std::size_t KeyFrameHandoff::clear() {
    std::lock_guard lock(mutex_);
    const std::size_t dropped = frames_.size();
    frames_.clear();
    return dropped;
}

// ---- shared by the sources -------------------------------------------------------------------

std::vector<std::uint64_t> moveIntoHandoff(std::deque<KeyFrame>& receiver, KeyFrameHandoff& handoff,
                                           std::size_t most) {
    std::vector<std::uint64_t> entered;
    const std::size_t count = std::min(receiver.size(), most);
    for (std::size_t i = 0; i < count; ++i) {
        const std::uint64_t number = receiver.front().packet_number;
        if (!handoff.push(receiver.front())) break;
        entered.push_back(number);
        receiver.pop_front();
    }
    return entered;
}

void recordFailure(SessionJournal::State& s, const std::string& why) {
    if (s.connection == ConnectionState::Connecting || s.connection == ConnectionState::Streaming) {
        s.connection = ConnectionState::Failed;
        s.last_error = why;
    }
    ++s.counters.errors;
    s.log(LogDirection::Local, LogKind::Error, why);
}

void recordUserStop(SessionJournal::State& s, std::size_t discarded, std::size_t playout_fill) {
    if (s.connection == ConnectionState::Connecting || s.connection == ConnectionState::Streaming)
        s.connection = ConnectionState::Stopped;
    s.counters.packets_discarded += discarded;
    s.receiver_fill = 0;
    s.paused_by_flow_control = false;
    s.current_frame_state = 0;
    s.log(LogDirection::Local, LogKind::Info, "stopped by the user");
    s.recordFill(playout_fill);
}

// ---- evaluation --------------------------------------------------------------------------------

KeyFrameEvaluator::KeyFrameEvaluator(const PlayerSettings& settings,
                                     const PlayerResources& resources)
    : settings_(settings), resources_(resources) {
    if (resources.names)
        for (const facs::NamedExpression& named : resources.names->entries())
            names_by_packet_.emplace(facs::formatPacket(named.expression), named.name);
}

KeyFrameEvaluator::Result KeyFrameEvaluator::evaluate(std::vector<facs::AuActivation> aus) {
    const facs::Expression expression{std::move(aus)};
    Result result;
    KeyFrame& key = result.key;
    key.canonical = facs::formatPacket(expression);
    if (auto named = names_by_packet_.find(key.canonical); named != names_by_packet_.end())
        key.name = named->second;
    const facs::Evaluation evaluation =
        facs::evaluate(expression, resources_.library,
                       settings_.use_rules ? &*resources_.rules : nullptr, settings_.mixer);
    key.refined = facs::formatFacs(evaluation.blend.output);
    key.muscles = facs::toDense(evaluation.muscles, resources_.library.channels());
    for (const std::string& token : evaluation.uncalibrated) {
        // Once per AU and side, whatever its intensity: "L12:0.3" -> "L12".
        const std::string unit = token.substr(0, token.find_first_not_of("LR0123456789"));
        if (reported_uncalibrated_.insert(unit).second) result.newly_uncalibrated.push_back(unit);
    }
    return result;
}

}  // namespace facsimile::stream
