#pragma once
// The remote player's measurements: the paper's Table 5 per expression, and session counters.
// Definitions (docs/player.md has them beside the paper's table):
//
//  - bytes: the packet's bytes on the wire, '{' to '}' inclusive (the paper's "Bytes Received").
//  - receive time: from the moment the player let the server send the packet (the connection, or
//    the player's latest acknowledgement or resume) to the arrival of its closing '}', on the
//    steady clock; 0 for a packet that was already waiting. On a stop-and-wait stream this is the
//    acknowledgement's round trip plus the server's pacing.
//  - playback duration: from the start of the key frame's transition to the first update() that
//    shows it fully, on the player's clock (Player Speed plus up to one display frame).
//  - bandwidth used: 8 x bytes / playback duration, in bits per second: what the stream needs to
//    be played live at this speed; also given as a percentage of a nominal link.

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace facsimile::stream {

/// One row of Table 5: every packet of one expression, keyed by its canonical packet text.
struct ExpressionStats {
    std::string expression;  ///< canonical packet, e.g. "{1,6,12,14}"
    std::string name;        ///< "happiness" when the expression set names it; may be empty
    std::size_t received{0};
    std::size_t played{0};
    std::uint64_t bytes_received{0};  ///< sum over received packets
    double receive_seconds{0.0};      ///< sum over received packets
    std::uint64_t bytes_played{0};    ///< sum over played packets
    double playback_seconds{0.0};     ///< sum over played packets

    double bytesPerPacket() const;
    double meanReceiveSeconds() const;
    double meanPlaybackSeconds() const;
    /// 8 x bytes_played / playback_seconds; 0 before anything was played.
    double bandwidthBitsPerSecond() const;
};

/// `bits_per_second` as a percentage of `link_bits_per_second`.
double bandwidthPercent(double bits_per_second, double link_bits_per_second);

/// Accumulates ExpressionStats rows in order of first appearance. At most kMaxRows distinct
/// expressions get a row of their own; the rest share the row kOtherRow, so that a long stream of
/// ever-different packets (an OpenFace clip) keeps bounded memory. Not thread-safe.
class StatisticsTable {
  public:
    static constexpr std::size_t kMaxRows = 256;
    static constexpr const char* kOtherRow = "(other)";

    void recordReceived(const std::string& expression, const std::string& name, std::size_t bytes,
                        double receive_seconds);
    void recordPlayed(const std::string& expression, const std::string& name, std::size_t bytes,
                      double playback_seconds);
    const std::vector<ExpressionStats>& rows() const { return rows_; }

  private:
    ExpressionStats& row(const std::string& expression, const std::string& name);

    std::vector<ExpressionStats> rows_;
    std::map<std::string, std::size_t> index_;
};

/// Per-session counts.
struct SessionCounters {
    std::size_t packets_received{0};   ///< data packets accepted into the Receiver
    std::size_t packets_played{0};     ///< key frames whose end frame was shown
    std::size_t packets_rejected{0};   ///< bad, oversized or unterminated packets (acknowledged)
    std::size_t packets_discarded{0};  ///< buffered packets dropped by a user stop
    std::size_t control_codes_received{0};
    std::size_t errors{0};  ///< every protocol error: rejected packets, stray bytes, bad codes
    std::size_t pauses{0};
    std::size_t resumes{0};
    std::size_t acks_sent{0};
    std::uint64_t bytes_received{0};  ///< everything read from the socket
    std::uint64_t bytes_sent{0};      ///< everything written to it
};

/// The Table 5 rows as CSV, one header line then one line per row: expression, name, received,
/// played, bytes per packet, mean receive s, mean playback s, bandwidth bit/s, bandwidth %.
std::string statisticsCsv(const std::vector<ExpressionStats>& rows, double link_bits_per_second);

}  // namespace facsimile::stream
