#include "stream/protocol.hpp"

#include <charconv>
#include <optional>
#include <stdexcept>
#include <system_error>

namespace facsimile::stream {
namespace {

bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

std::string withoutSpace(std::string_view text) {
    std::string out;
    for (char c : text)
        if (!isSpace(c)) out += c;
    return out;
}

/// "-12" or "7": an optional minus and digits only. Out-of-range values come back as nullopt
/// with `numeric` still set, so that they are reported as unknown codes rather than as AUs.
std::optional<long> controlValue(const std::string& body, bool& numeric) {
    numeric = false;
    if (body.empty()) return std::nullopt;
    std::size_t start = body[0] == '-' ? 1 : 0;
    if (start == body.size()) return std::nullopt;
    for (std::size_t i = start; i < body.size(); ++i)
        if (body[i] < '0' || body[i] > '9') return std::nullopt;
    numeric = true;
    long value = 0;
    auto [ptr, ec] = std::from_chars(body.data(), body.data() + body.size(), value);
    if (ec != std::errc() || ptr != body.data() + body.size()) return std::nullopt;
    return value;
}

WireEvent errorEvent(WireError error, std::size_t bytes, std::string text, std::string reason) {
    WireEvent event;
    event.kind = WireEvent::Kind::Error;
    event.error = error;
    event.bytes = bytes;
    event.text = std::move(text);
    event.reason = std::move(reason);
    return event;
}

std::string quote(std::string_view bytes) {
    return "'" + printable(bytes) + "'";
}

}  // namespace

std::string_view controlPacket(ControlCode code) {
    switch (code) {
        case ControlCode::Ack:
            return "{1}";
        case ControlCode::Pause:
            return "{-1}";
        case ControlCode::EndOfTransmission:
            return "{-2}";
        case ControlCode::Resume:
            return "{-3}";
        case ControlCode::Stop:
            return "{-4}";
    }
    return "{1}";
}

std::string_view controlName(ControlCode code) {
    switch (code) {
        case ControlCode::Ack:
            return "ack";
        case ControlCode::Pause:
            return "pause";
        case ControlCode::EndOfTransmission:
            return "end of transmission";
        case ControlCode::Resume:
            return "resume";
        case ControlCode::Stop:
            return "stop";
    }
    return "ack";
}

std::string_view wireErrorName(WireError error) {
    switch (error) {
        case WireError::StrayBytes:
            return "stray bytes";
        case WireError::Oversized:
            return "oversized packet";
        case WireError::Unterminated:
            return "unterminated packet";
        case WireError::BadPacket:
            return "bad packet";
        case WireError::UnexpectedCode:
            return "unexpected control code";
    }
    return "stray bytes";
}

bool WireEvent::isPacket() const {
    if (kind == Kind::Data) return true;
    if (kind == Kind::Control) return false;
    if (kind == Kind::Extension) return extension.type == ExtensionPacket::Type::Timed;
    return error == WireError::Oversized || error == WireError::Unterminated ||
           error == WireError::BadPacket;
}

void PacketAssembler::feed(std::string_view bytes, std::vector<WireEvent>& events) {
    for (char c : bytes) {
        if (c == '{') {
            if (in_packet_) reportUnterminated(events, false);
            flushStray(events);
            in_packet_ = true;
            packet_.assign(1, c);
            packet_bytes_ = 1;
            continue;
        }
        if (in_packet_) {
            ++packet_bytes_;
            if (packet_bytes_ <= kMaxPacketBytes) packet_ += c;
            if (c == '}') closePacket(events);
            continue;
        }
        if (isSpace(c)) {
            // A newline ends a run of stray bytes, so a person typing into `nc` hears about a
            // mistyped line at once; other whitespace only separates the preview's words.
            if (c == '\n') {
                flushStray(events);
            } else if (stray_bytes_ > 0 && !stray_preview_.empty() &&
                       stray_preview_.back() != ' ') {
                stray_preview_ += ' ';
            }
            continue;
        }
        ++stray_bytes_;
        if (stray_preview_.size() < 64) stray_preview_ += c;
        if (stray_bytes_ >= kMaxStrayRunBytes) flushStray(events);
    }
}

std::vector<WireEvent> PacketAssembler::feed(std::string_view bytes) {
    std::vector<WireEvent> events;
    feed(bytes, events);
    return events;
}

void PacketAssembler::finish(std::vector<WireEvent>& events) {
    if (in_packet_) reportUnterminated(events, true);
    flushStray(events);
}

std::vector<WireEvent> PacketAssembler::finish() {
    std::vector<WireEvent> events;
    finish(events);
    return events;
}

void PacketAssembler::flushStray(std::vector<WireEvent>& events) {
    if (stray_bytes_ == 0) return;
    while (!stray_preview_.empty() && stray_preview_.back() == ' ') stray_preview_.pop_back();
    std::string reason =
        std::to_string(stray_bytes_) + " stray byte" + (stray_bytes_ == 1 ? "" : "s") +
        " outside any packet: " + quote(stray_preview_) + " (packets are enclosed in '{' and '}')";
    events.push_back(errorEvent(WireError::StrayBytes, stray_bytes_, printable(stray_preview_),
                                std::move(reason)));
    stray_bytes_ = 0;
    stray_preview_.clear();
}

void PacketAssembler::reportUnterminated(std::vector<WireEvent>& events, bool at_end) {
    std::string reason =
        at_end ? "the stream ended inside packet " + quote(packet_)
               : "packet " + quote(packet_) + " was never closed: a new '{' began before its '}'";
    if (packet_bytes_ > kMaxPacketBytes)
        reason += " (and it was over the " + std::to_string(kMaxPacketBytes) + "-byte limit)";
    events.push_back(
        errorEvent(WireError::Unterminated, packet_bytes_, printable(packet_), std::move(reason)));
    in_packet_ = false;
    packet_.clear();
    packet_bytes_ = 0;
}

void PacketAssembler::closePacket(std::vector<WireEvent>& events) {
    in_packet_ = false;
    if (packet_bytes_ > kMaxPacketBytes) {
        events.push_back(errorEvent(WireError::Oversized, packet_bytes_, printable(packet_),
                                    "packet " + quote(packet_) + " of " +
                                        std::to_string(packet_bytes_) + " bytes is over the " +
                                        std::to_string(kMaxPacketBytes) + "-byte limit; skipped"));
    } else {
        WireEvent event = interpret(std::move(packet_));
        event.bytes = packet_bytes_;
        events.push_back(std::move(event));
    }
    packet_.clear();
    packet_bytes_ = 0;
}

WireEvent PacketAssembler::interpret(std::string packet) const {
    const std::string body = withoutSpace(std::string_view(packet).substr(1, packet.size() - 2));
    if (isExtensionBody(body)) return interpretExtension(std::move(packet), body);
    bool numeric = false;
    const std::optional<long> value = controlValue(body, numeric);
    if (sender_ == Sender::Server) {
        if (numeric && body[0] == '-') {
            if (value == static_cast<long>(ControlCode::EndOfTransmission)) {
                WireEvent event;
                event.kind = WireEvent::Kind::Control;
                event.code = ControlCode::EndOfTransmission;
                event.text = std::move(packet);
                return event;
            }
            return errorEvent(WireError::UnexpectedCode, 0, printable(packet),
                              "control code " + quote(body) +
                                  " is not one a server sends (only -2, end of transmission)");
        }
        try {
            WireEvent event;
            event.kind = WireEvent::Kind::Data;
            event.expression = facs::parseExpression(packet);
            event.text = std::move(packet);
            return event;
        } catch (const facs::NotationError& error) {
            return errorEvent(WireError::BadPacket, 0, printable(packet),
                              "bad packet " + quote(packet) + ": " + error.reason() + " (byte " +
                                  std::to_string(error.position()) + ")");
        }
    }
    // From a client: control codes only.
    if (!numeric)
        return errorEvent(WireError::BadPacket, 0, printable(packet),
                          "packet " + quote(packet) +
                              " is not a control code (a client sends only {1}, {-1}, {-3} "
                              "and {-4})");
    for (ControlCode code :
         {ControlCode::Ack, ControlCode::Pause, ControlCode::Resume, ControlCode::Stop}) {
        if (value == static_cast<long>(code)) {
            WireEvent event;
            event.kind = WireEvent::Kind::Control;
            event.code = code;
            event.text = std::move(packet);
            return event;
        }
    }
    if (value == static_cast<long>(ControlCode::EndOfTransmission))
        return errorEvent(WireError::UnexpectedCode, 0, printable(packet),
                          "control code -2 (end of transmission) is the server's, not a client's");
    return errorEvent(WireError::UnexpectedCode, 0, printable(packet),
                      "control code " + quote(body) +
                          " is not one a client sends (1 ack, -1 pause, -3 resume, -4 stop)");
}

WireEvent PacketAssembler::interpretExtension(std::string packet, const std::string& body) const {
    // A hello comes from clients only; accepts and timed frames from servers only.
    const bool hello = body.front() == '?';
    if (hello != (sender_ == Sender::Client))
        return errorEvent(WireError::UnexpectedCode, 0, printable(packet),
                          "packet " + quote(packet) + " is an extension packet " +
                              (hello ? "only a client sends (a hello)" : "only a server sends"));
    try {
        WireEvent event;
        event.kind = WireEvent::Kind::Extension;
        event.extension = parseExtensionBody(body);
        event.text = std::move(packet);
        return event;
    } catch (const facs::NotationError& error) {
        return errorEvent(WireError::BadPacket, 0, printable(packet),
                          "bad extension packet " + quote(packet) + ": " + error.reason());
    }
}

std::string printable(std::string_view bytes, std::size_t limit) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    for (char c : bytes) {
        if (out.size() >= limit) {
            out += "...";
            break;
        }
        const auto byte = static_cast<unsigned char>(c);
        if (c == '\n') {
            out += "\\n";
        } else if (c == '\r') {
            out += "\\r";
        } else if (c == '\t') {
            out += "\\t";
        } else if (byte < 0x20 || byte >= 0x7f) {
            out += "\\x";
            out += kHex[byte >> 4];
            out += kHex[byte & 0xf];
        } else {
            out += c;
        }
    }
    return out;
}

HostPort parseHostPort(std::string_view text, std::string_view default_host) {
    const std::string original(text);
    auto fail = [&](const std::string& why) -> HostPort {
        throw std::invalid_argument("'" + original + "': " + why +
                                    " (expected [HOST:]PORT, e.g. 9999 or 127.0.0.1:9999)");
    };
    while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
    HostPort result;
    std::string_view port_text = text;
    if (!text.empty() && text.front() == '[') {
        const std::size_t close = text.find(']');
        if (close == std::string_view::npos) return fail("missing ']' after the IPv6 address");
        result.host = std::string(text.substr(1, close - 1));
        if (close + 1 >= text.size() || text[close + 1] != ':') return fail("no port after ']'");
        port_text = text.substr(close + 2);
    } else if (const std::size_t colon = text.rfind(':'); colon != std::string_view::npos) {
        if (text.find(':') != colon) return fail("write IPv6 addresses in brackets: [::1]:9999");
        result.host = std::string(text.substr(0, colon));
        port_text = text.substr(colon + 1);
    } else {
        result.host = std::string(default_host);
    }
    if (result.host.empty()) return fail("the host is empty");
    if (port_text.empty()) return fail("no port");
    int port = 0;
    auto [ptr, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
    if (ec != std::errc() || ptr != port_text.data() + port_text.size())
        return fail("port '" + std::string(port_text) + "' is not a number");
    if (port < 1 || port > 65535)
        return fail("port " + std::string(port_text) + " is outside 1..65535");
    result.port = port;
    return result;
}

std::string formatHostPort(std::string_view host, int port) {
    if (host.find(':') != std::string_view::npos)
        return "[" + std::string(host) + "]:" + std::to_string(port);
    return std::string(host) + ":" + std::to_string(port);
}

}  // namespace facsimile::stream
