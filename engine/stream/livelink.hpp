#pragma once
// Epic's Live Link Face app (iPhone), "Live Link (ARKit)" mode: one UDP datagram per tracked frame
// (docs/ingest.md). Packet version 6, every number big-endian:
//
//   u8 version (6) | i32 length + UTF-8 device id | i32 length + UTF-8 subject name |
//   i32 frame number | f32 sub-frame | i32 rate numerator | i32 rate denominator |
//   u8 curve count (61) | f32 x 61 curves in kLiveLinkCurveNames' order
//
// A header-only datagram (the two strings and nothing after them) means "no face in view".
// The codec is pure: no sockets, no threads, no allocation beyond the strings it returns.

#include <array>
#include <cstddef>
#include <cstdint>
#include <istream>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::stream {

inline constexpr int kLiveLinkDefaultPort = 11111;
inline constexpr std::uint8_t kLiveLinkVersion = 6;
inline constexpr std::size_t kLiveLinkCurveCount = 61;
/// Largest datagram taken for a Live Link packet: a face packet is 270 bytes plus its two names,
/// and no device id or subject name needs kilobytes.
inline constexpr std::size_t kLiveLinkMaxDatagram = 2048;

/// The 61 curves in packet order (UE's EARFaceBlendShape), by their ARKit names as the mapping
/// (arkit_mapping.hpp) knows them: "eyeBlinkLeft" ... "tongueOut", then "headYaw", "headPitch",
/// "headRoll", "leftEyeYaw" ... "rightEyeRoll". Rotations are degrees/180.
const std::array<std::string_view, kLiveLinkCurveCount>& liveLinkCurveNames();

struct LiveLinkFrame {
    std::string device_id;
    std::string subject;
    std::int32_t frame_number{0};
    float sub_frame{0.0f};
    std::int32_t rate_numerator{60};
    std::int32_t rate_denominator{1};
    std::array<float, kLiveLinkCurveCount> curves{};
};

struct LiveLinkPacket {
    enum class Kind { Face, NoFace, Malformed };
    Kind kind{Kind::Malformed};
    LiveLinkFrame frame;  ///< Face: everything; NoFace: device_id and subject
    std::string problem;  ///< Malformed: what is wrong, e.g. "version 5, not 6"
};

/// Decodes one datagram. Malformed: empty, over kLiveLinkMaxDatagram, another version, a string
/// length past the end, a frame block cut short or followed by extra bytes, a curve count other
/// than 61, a rate with denominator 0, a curve that is NaN or infinite.
LiveLinkPacket decodeLiveLink(std::span<const std::uint8_t> datagram);

/// A recording of Live Link datagrams as they arrived (`serve livelink://... --record FILE`, or
/// made by tools/make_livelink_session.py): this line, then one record a datagram,
///   f64 seconds since the recording's start (IEEE-754 bits, big-endian) | u32 length | datagram
/// every field big-endian like the datagrams themselves.
inline constexpr std::string_view kLiveLinkRecordingMagic = "facsimile live link recording 1\n";
/// Appends one record.
void writeLiveLinkRecord(std::ostream& out, double seconds, std::span<const std::uint8_t> datagram);

/// The datagram for `frame`: a face packet, or with `face` false the header-only "no face" one.
/// For test senders and recordings of the project's own making.
std::vector<std::uint8_t> encodeLiveLink(const LiveLinkFrame& frame, bool face = true);

}  // namespace facsimile::stream
