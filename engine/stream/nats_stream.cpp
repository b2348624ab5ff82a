#include "stream/nats_stream.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "stream/encoding.hpp"
#include "stream/extension.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

namespace {

constexpr std::string_view kScheme = "nats://";

std::string quotedText(std::string_view text) {
    return "'" + printable(text, 80) + "'";
}

/// "HOST:PORT", "HOST" (the NATS port) or "[V6]:PORT".
HostPort parseNatsServer(std::string_view item) {
    const bool digits_only = !item.empty() && std::all_of(item.begin(), item.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c));
    });
    if (item.find(':') == std::string_view::npos && !digits_only && !item.empty())
        return HostPort{std::string(item), kDefaultNatsPort};
    return parseHostPort(item);
}

}  // namespace

std::string subjectProblem(std::string_view subject) {
    if (subject.empty()) return "the subject is empty";
    for (const char c : subject) {
        const auto byte = static_cast<unsigned char>(c);
        if (std::isspace(byte) || std::iscntrl(byte)) return "a subject has no spaces";
        if (c == '*' || c == '>')
            return "a wildcard ('*', '>') names many subjects, not one stream";
    }
    if (subject.front() == '.' || subject.back() == '.' ||
        subject.find("..") != std::string_view::npos)
        return "a subject is tokens separated by '.', none empty";
    return "";
}

NatsAddress parseNatsAddress(std::string_view text) {
    const std::string original(text);
    auto fail = [&](const std::string& why) -> NatsAddress {
        throw std::invalid_argument(
            "'" + original + "': " + why +
            " (expected nats://HOST:PORT/SUBJECT, e.g. nats://127.0.0.1:4222/face.alice, or "
            "several servers: nats://a:4222,b:4222/face.alice)");
    };
    if (text.substr(0, kScheme.size()) == kScheme) text.remove_prefix(kScheme.size());
    const std::size_t slash = text.find('/');
    if (slash == std::string_view::npos) return fail("no subject after the server");
    NatsAddress address;
    address.subject = std::string(text.substr(slash + 1));
    if (const std::string problem = subjectProblem(address.subject); !problem.empty())
        return fail("subject " + quotedText(address.subject) + ": " + problem);
    std::string_view servers = text.substr(0, slash);
    if (servers.empty()) return fail("no server before the subject");
    while (true) {
        const std::size_t comma = servers.find(',');
        const std::string_view item = servers.substr(0, comma);
        if (item.empty()) return fail("an empty server in the list");
        try {
            address.servers.push_back(parseNatsServer(item));
        } catch (const std::invalid_argument& error) {
            return fail(std::string("server ") + error.what());
        }
        if (comma == std::string_view::npos) break;
        servers.remove_prefix(comma + 1);
    }
    return address;
}

std::string formatNatsAddress(const NatsAddress& address) {
    std::string text(kScheme);
    // Appended piece by piece (GCC 12 at -O3: a false -Wstringop-overflow on "," + temporary).
    for (std::size_t i = 0; i < address.servers.size(); ++i) {
        if (i) text += ',';
        text += formatHostPort(address.servers[i].host, address.servers[i].port);
    }
    text += '/';
    text += address.subject;
    return text;
}

std::vector<std::string> natsServerUrls(const NatsAddress& address) {
    std::vector<std::string> urls;
    for (const HostPort& server : address.servers)
        urls.push_back(std::string(kScheme) + formatHostPort(server.host, server.port));
    return urls;
}

// ---- messages ----------------------------------------------------------------------------------

std::string formatNatsMessage(const NatsMessage& message) {
    std::string text = message.publisher + " " + std::to_string(message.sequence) + " ";
    switch (message.type) {
        case NatsMessage::Type::Key:
            return text + "k " + formatMilliseconds(message.seconds) + " " + message.packet;
        case NatsMessage::Type::Delta:
            return text + "d " + message.packet;
        case NatsMessage::Type::End:
            return text + "e";
    }
    return text;
}

NatsMessage parseNatsMessage(std::string_view text) {
    auto fail = [&](const std::string& why) -> NatsMessage {
        throw std::invalid_argument("message " + quotedText(text) + ": " + why);
    };
    auto word = [&](std::string_view& rest) {
        const std::size_t space = rest.find(' ');
        const std::string_view first = rest.substr(0, space);
        rest = space == std::string_view::npos ? std::string_view{} : rest.substr(space + 1);
        return first;
    };
    std::string_view rest = text;
    NatsMessage message;
    message.publisher = std::string(word(rest));
    if (message.publisher.empty()) return fail("no publisher id");
    const std::string_view sequence = word(rest);
    const auto [end, ec] =
        std::from_chars(sequence.data(), sequence.data() + sequence.size(), message.sequence);
    if (sequence.empty() || ec != std::errc() || end != sequence.data() + sequence.size() ||
        message.sequence == 0)
        return fail("sequence " + quotedText(sequence) + " is not a whole number from 1");
    const std::string_view type = word(rest);
    if (type == "e") {
        message.type = NatsMessage::Type::End;
        if (!rest.empty()) return fail("an end carries nothing after 'e'");
        return message;
    }
    if (type == "k") {
        message.type = NatsMessage::Type::Key;
        const std::string_view seconds = word(rest);
        const auto [time_end, time_ec] =
            std::from_chars(seconds.data(), seconds.data() + seconds.size(), message.seconds);
        if (seconds.empty() || time_ec != std::errc() ||
            time_end != seconds.data() + seconds.size() || !std::isfinite(message.seconds) ||
            message.seconds < 0.0)
            return fail("key time " + quotedText(seconds) + " is not a number of seconds >= 0");
    } else if (type == "d") {
        message.type = NatsMessage::Type::Delta;
    } else {
        return fail("type " + quotedText(type) + " is not k (key), d (delta) or e (end)");
    }
    if (rest.empty()) return fail("no packet");
    message.packet = std::string(rest);
    return message;
}

// ---- decoding ----------------------------------------------------------------------------------

NatsStreamDecoder::Outcome NatsStreamDecoder::feed(std::string_view text, Frame& frame,
                                                   std::string& problem) {
    NatsMessage message;
    try {
        message = parseNatsMessage(text);
    } catch (const std::invalid_argument& error) {
        problem = error.what();
        return Outcome::Invalid;
    }
    if (message.publisher != publisher_) {
        // A new publisher (or a restarted one): its numbers and times start again. Times go on
        // from the last one handed out, so a subscriber's clock never runs back.
        publisher_ = message.publisher;
        ++publishers_;
        last_sequence_ = 0;
        if (synced_) ++resyncs_;
        synced_ = false;
        last_in_.reset();
        offset_ = last_out_ ? *last_out_ : 0.0;
    }
    if (message.sequence <= last_sequence_) {
        ++duplicates_;
        return Outcome::Duplicate;
    }
    if (last_sequence_ != 0 && message.sequence > last_sequence_ + 1) {
        missed_ += message.sequence - last_sequence_ - 1;
        // A lost delta leaves the set unknown until the next key; a lost key loses nothing.
        if (synced_) ++resyncs_;
        synced_ = false;
    }
    last_sequence_ = message.sequence;

    double seconds = 0.0;
    switch (message.type) {
        case NatsMessage::Type::End:
            return Outcome::Ended;
        case NatsMessage::Type::Key: {
            if (synced_ && last_in_ && message.seconds <= *last_in_)
                return Outcome::Skipped;  // the set the deltas already built
            try {
                state_ = facs::parseExpression(message.packet).units;
            } catch (const facs::NotationError& error) {
                problem = "key " + quotedText(message.packet) + ": " + error.what();
                return Outcome::Invalid;
            }
            synced_ = true;
            seconds = message.seconds;
            break;
        }
        case NatsMessage::Type::Delta: {
            std::string_view body = message.packet;
            if (body.size() < 2 || body.front() != '{' || body.back() != '}') {
                problem = "delta " + quotedText(message.packet) + " is not a packet in braces";
                return Outcome::Invalid;
            }
            body = body.substr(1, body.size() - 2);
            ExtensionPacket timed;
            try {
                if (!isExtensionBody(body)) throw facs::NotationError(0, "not a timed frame");
                timed = parseExtensionBody(body);
                if (timed.type != ExtensionPacket::Type::Timed || !timed.seconds)
                    throw facs::NotationError(0, "not a timed frame");
            } catch (const facs::NotationError& error) {
                problem = "delta " + quotedText(message.packet) + ": " + error.what();
                return Outcome::Invalid;
            }
            if (!synced_) return Outcome::Skipped;  // wait for a key
            applyChanges(state_, timed.aus);
            seconds = *timed.seconds;
            break;
        }
    }
    if (last_in_) seconds = std::max(seconds, *last_in_);
    last_in_ = seconds;
    frame.aus = state_;
    frame.seconds = std::max(offset_ + seconds, last_out_.value_or(0.0));
    last_out_ = frame.seconds;
    return Outcome::Frame;
}

}  // namespace facsimile::stream
