#pragma once
// The wire protocol between the AU stream server and the remote player (docs/protocol.md).
//
// Everything on the wire is a packet: '{', a body, '}'. Server -> client bodies are AU sets in the
// token grammar of facs/notation.hpp ("{1,6,12,14}", "{6C,12D}", "{12:0.75,L14}", "{}" = neutral)
// or the control code -2 (end of transmission). Client -> server bodies are control codes only:
// 1 (packet received), -1 (pause), -3 (resume), -4 (stop). Whitespace between packets and inside
// them is ignored. "{1}" is therefore AU 1 when the server sends it and an acknowledgement when a
// client sends it: who sent the bytes decides how they read.
//
// PacketAssembler turns a byte stream, cut into chunks anywhere, into events. It is pure (no I/O,
// no clock, no threads) and its memory is bounded by kMaxPacketBytes whatever the input.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "facs/notation.hpp"
#include "stream/extension.hpp"

namespace facsimile::stream {

inline constexpr int kDefaultPort = 9999;
/// Largest packet either side accepts, braces included. Larger packets are skipped whole.
inline constexpr std::size_t kMaxPacketBytes = 1024;
/// Longest run of stray bytes (outside any packet) reported as one error.
inline constexpr std::size_t kMaxStrayRunBytes = 1024;

/// The paper's control constants (section 4.3.1), by their value on the wire.
enum class ControlCode {
    Ack = 1,                 ///< client: the packet arrived
    Pause = -1,              ///< client: stop sending until Resume
    EndOfTransmission = -2,  ///< server: nothing more will come
    Resume = -3,             ///< client: the Receiver has room again
    Stop = -4,               ///< client: the user ended the session
};

/// The packet for a control code: "{1}", "{-1}", "{-2}", "{-3}", "{-4}".
std::string_view controlPacket(ControlCode code);
/// A short lower-case name: "ack", "pause", "end of transmission", "resume", "stop".
std::string_view controlName(ControlCode code);

/// Who wrote the bytes being assembled; decides which packets are valid.
enum class Sender { Server, Client };

/// What kind of problem an Error event reports.
enum class WireError {
    StrayBytes,      ///< non-whitespace bytes outside any packet
    Oversized,       ///< a packet longer than kMaxPacketBytes
    Unterminated,    ///< a packet cut short by a new '{' or by the end of the stream
    BadPacket,       ///< a complete packet whose body does not parse (e.g. AU 99)
    UnexpectedCode,  ///< a control code this sender never sends (e.g. {-7}, or {-2} from a client)
};

std::string_view wireErrorName(WireError error);

struct WireEvent {
    /// Extension: an opt-in packet of extension.hpp ({?...} hello from a client, {=...} accept
    /// or {@...} timed frame from a server).
    enum class Kind { Data, Control, Error, Extension };
    Kind kind{Kind::Error};
    /// Bytes the event consumed on the wire: the whole packet for Data and Control, braces and
    /// inner whitespace included; for errors the bytes skipped.
    std::size_t bytes{0};
    /// Data and Control: the packet exactly as received. Errors: a printable preview.
    std::string text;
    facs::Expression expression;             ///< Data only
    ControlCode code{ControlCode::Ack};      ///< Control only
    ExtensionPacket extension;               ///< Extension only
    WireError error{WireError::StrayBytes};  ///< Error only
    std::string reason;                      ///< Error only: a sentence naming the problem

    /// True when the event stands for one packet the sender meant to send (a Data packet, a timed
    /// frame or a rejected packet; not stray bytes, a control code, a hello or an accept): the
    /// player acknowledges these, so that a bad packet cannot stall a stop-and-wait server.
    bool isPacket() const;
};

/// Reassembles packets from arbitrary chunks. Feeding the same bytes in any chunking produces the
/// same events. Not thread-safe; one per connection direction.
class PacketAssembler {
  public:
    explicit PacketAssembler(Sender sender) : sender_(sender) {}

    /// Appends the events completed by `bytes` to `events`.
    void feed(std::string_view bytes, std::vector<WireEvent>& events);
    std::vector<WireEvent> feed(std::string_view bytes);
    /// The stream ended: reports a packet left open or stray bytes not yet reported, then resets.
    void finish(std::vector<WireEvent>& events);
    std::vector<WireEvent> finish();

    /// True while a packet has been opened but not closed.
    bool insidePacket() const { return in_packet_; }

  private:
    void closePacket(std::vector<WireEvent>& events);
    void flushStray(std::vector<WireEvent>& events);
    void reportUnterminated(std::vector<WireEvent>& events, bool at_end);
    WireEvent interpret(std::string packet) const;
    WireEvent interpretExtension(std::string packet, const std::string& body) const;

    Sender sender_;
    bool in_packet_{false};
    std::string packet_;           ///< the open packet, while at most kMaxPacketBytes
    std::size_t packet_bytes_{0};  ///< bytes of the open packet so far, also past the limit
    std::string stray_preview_;
    std::size_t stray_bytes_{0};
};

/// A printable, bounded rendering of wire bytes for log lines: control bytes as \xNN, newlines as
/// \n, cut after `limit` characters with "...".
std::string printable(std::string_view bytes, std::size_t limit = 40);

/// A server address "[HOST:]PORT": "9999", "localhost:9999", "10.0.0.2:9999", "[::1]:9999".
struct HostPort {
    std::string host;
    int port{kDefaultPort};
};
/// Parses "[HOST:]PORT"; HOST defaults to `default_host`. Throws std::invalid_argument naming the
/// text and the problem (no port, port outside 1..65535, empty host).
HostPort parseHostPort(std::string_view text, std::string_view default_host = "127.0.0.1");
/// "host:port", with IPv6 hosts in brackets.
std::string formatHostPort(std::string_view host, int port);

}  // namespace facsimile::stream
