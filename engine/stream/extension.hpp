#pragma once
// The protocol's opt-in extensions (docs/protocol.md, "Extensions"): cheaper stream modes that a
// player asks for and a server grants, so that a paper-only peer (nc, the paper's own client)
// never sees a byte the paper does not define.
//
//   hello   client -> server   {?changes,keyframes}    the modes the player can play
//   accept  server -> client   {=keyframes@1.24}       the mode the server will send from now on;
//                                                      @ the source time of the AU set the player
//                                                      already has (absent: none yet); {=full}
//                                                      says paper packets go on
//   timed   server -> client   {@2.44,4:.3,12B,26:0}   a frame at source time 2.44 s: only the
//                                                      AUs that changed, 0 switches one off
//
// A player sends a hello only when told to (PlayerSettings::extensions), as its first bytes; a
// server switches only after a hello that offers its mode, at the next packet boundary. Timed
// frames carry their source time, and the player's transition into a frame lasts from the time
// of the frame before it to its own, so the stream's own clock drives playback.
//
// Intensities on an extension's wire are quantised to whole hundredths (Hundredths): every value
// is written exactly, in the shortest form the token grammar of facs/notation.hpp reads back
// ("12" for 1, "12B" for 0.4, "12:.35", "12:0"). Times are whole milliseconds ("2.44", "3").

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facs/notation.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

/// What a server sends after the negotiation. Full is the paper's: every frame, absolute.
enum class StreamMode { Full, Changes, Keyframes, Live };

/// "full", "changes", "keyframes", "live".
std::string_view streamModeName(StreamMode mode);
/// The mode named `text`, or nullopt.
std::optional<StreamMode> parseStreamMode(std::string_view text);

/// One extension packet, as PacketAssembler reads it.
struct ExtensionPacket {
    enum class Type { Hello, Accept, Timed };
    Type type{Type::Timed};
    std::vector<StreamMode> modes;        ///< Hello: the modes offered, known ones only
    std::vector<std::string> unknown;     ///< Hello: names offered that this build does not know
    StreamMode mode{StreamMode::Full};    ///< Accept
    std::optional<double> seconds;        ///< Accept: base time (optional); Timed: its time
    std::vector<facs::AuActivation> aus;  ///< Timed: the AUs that changed (0 = off)
};

/// True when a packet body (braces and whitespace removed) is an extension's: it starts with
/// '?', '=' or '@', which no paper packet does.
bool isExtensionBody(std::string_view body);

/// Parses an extension body (without braces and whitespace). Throws facs::NotationError whose
/// reason names the problem (unknown mode in an accept, a bad time, a bad AU token).
ExtensionPacket parseExtensionBody(std::string_view body);

/// "{?changes,keyframes}".
std::string helloPacket(const std::vector<StreamMode>& modes);
/// "{=keyframes@1.24}", or "{=full}" / "{=changes}" without a base time.
std::string acceptPacket(StreamMode mode, std::optional<double> base_seconds);
/// "{@2.44,4:.3,12B,26:0}": `aus` in the order given, each intensity written exactly as its
/// whole hundredths (see Hundredths); `seconds` rounded to the millisecond.
std::string timedPacket(double seconds, const std::vector<facs::AuActivation>& aus);

/// Intensity 0..1 as whole hundredths (0..100), rounded to nearest; the unit of quantisation on
/// an extension's wire.
int toHundredths(double intensity);
/// The token for one AU at `hundredths`/100: "12", "12B", "L12:.35", "12:0".
std::string hundredthsToken(int au, facs::Side side, int hundredths);

}  // namespace facsimile::stream
