#pragma once
// An AU stream on NATS (docs/scaling.md): where it is (a nats:// URL: cluster members and a
// subject), and how its messages are written and read back. Pure functions and one decoder; the
// client library is behind nats_connection.hpp.
//
// One message a packet, plain text, each starting with the publisher's run id and a sequence
// number that grows by one a message (from 1), so a subscriber sees loss, duplicates and reorder:
//
//   ID SEQ k SECONDS PACKET   a key: the whole AU set at source time SECONDS, a paper packet
//   ID SEQ d PACKET           a delta: a timed frame of the changes or keyframes mode
//                             (extension.hpp), which changes the set the last frame left
//   ID SEQ e                  the end of the stream (the source ended)
//
// In the full mode every frame is a key. In the changes and keyframes modes the publisher also
// sends a key every key interval (the state its deltas have built), so a late joiner, or one that
// lost a delta, starts from a whole face rather than replaying deltas against one it never saw.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "facs/notation.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {

/// The NATS client library's port when a server in a URL gives none.
inline constexpr int kDefaultNatsPort = 4222;

/// Where a stream is on NATS: nats://HOST[:PORT][,HOST[:PORT]...]/SUBJECT.
struct NatsAddress {
    std::vector<HostPort> servers;  ///< cluster members, tried in this order
    std::string subject;            ///< "face.alice"
};

/// Why `subject` cannot name one stream, or "" when it can: tokens separated by '.', each
/// non-empty, no whitespace or control characters, and no wildcard ('*', '>'): one subject is
/// one stream, for publishing and subscribing alike.
std::string subjectProblem(std::string_view subject);

/// Parses "nats://a:4222,b:4222/face.alice" (the scheme may be left out). Throws
/// std::invalid_argument naming the text and the problem: no subject, a bad subject, an empty or
/// bad server.
NatsAddress parseNatsAddress(std::string_view text);
/// "nats://127.0.0.1:4222,127.0.0.1:4223/face.alice".
std::string formatNatsAddress(const NatsAddress& address);
/// "nats://HOST:PORT", one per server, for the client library.
std::vector<std::string> natsServerUrls(const NatsAddress& address);

/// One message, as written.
struct NatsMessage {
    enum class Type { Key, Delta, End };
    std::string publisher;  ///< run id: a word without spaces
    std::uint64_t sequence{0};
    Type type{Type::Key};
    double seconds{0.0};  ///< Key: source time of the set
    std::string packet;   ///< Key: a paper packet; Delta: a timed packet; End: empty
};

std::string formatNatsMessage(const NatsMessage& message);
/// Throws std::invalid_argument naming what is wrong (quoting at most the start of the text).
NatsMessage parseNatsMessage(std::string_view text);

/// A subscriber's side: turns messages into whole AU sets with times, in order, each at most once.
/// Not thread-safe.
class NatsStreamDecoder {
  public:
    struct Frame {
        std::vector<facs::AuActivation> aus;  ///< the whole set
        double seconds{0.0};                  ///< non-decreasing over the decoder's life
    };
    enum class Outcome {
        Frame,      ///< `frame` holds the next set
        Ended,      ///< the publisher ended the stream
        Skipped,    ///< nothing to play: a repeat of a key, or a delta before any key
        Duplicate,  ///< a sequence number already seen (or older): dropped
        Invalid,    ///< not a stream message, or a packet that does not parse: see `problem`
    };

    Outcome feed(std::string_view text, Frame& frame, std::string& problem);

    /// Messages missing between those that came (sequence gaps).
    std::uint64_t missed() const { return missed_; }
    std::uint64_t duplicates() const { return duplicates_; }
    /// Times the decoder waited for a key after losing deltas (or at the start).
    std::uint64_t resyncs() const { return resyncs_; }
    /// Publishers seen: more than one when a publisher restarted.
    std::uint64_t publishers() const { return publishers_; }
    bool synced() const { return synced_; }

  private:
    std::string publisher_;
    std::uint64_t last_sequence_{0};
    bool synced_{false};
    std::vector<facs::AuActivation> state_;
    std::optional<double> last_out_;  ///< the latest time handed out
    double offset_{0.0};              ///< added to a later publisher's times: they go on
    std::optional<double> last_in_;   ///< the latest time of the current publisher
    std::uint64_t missed_{0};
    std::uint64_t duplicates_{0};
    std::uint64_t resyncs_{0};
    std::uint64_t publishers_{0};
};

}  // namespace facsimile::stream
