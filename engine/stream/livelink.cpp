#include "stream/livelink.hpp"

#include <bit>
#include <cmath>
#include <cstring>

namespace facsimile::stream {
namespace {

/// Reads big-endian fields off a datagram; each read reports whether the bytes were there.
class BigEndianReader {
  public:
    explicit BigEndianReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

    std::size_t remaining() const { return bytes_.size() - offset_; }
    std::size_t offset() const { return offset_; }

    bool u8(std::uint8_t& value) {
        if (remaining() < 1) return false;
        value = bytes_[offset_++];
        return true;
    }
    bool u32(std::uint32_t& value) {
        if (remaining() < 4) return false;
        value = 0;
        for (int i = 0; i < 4; ++i) value = (value << 8) | bytes_[offset_++];
        return true;
    }
    bool i32(std::int32_t& value) {
        std::uint32_t raw = 0;
        if (!u32(raw)) return false;
        value = std::bit_cast<std::int32_t>(raw);
        return true;
    }
    bool f32(float& value) {
        std::uint32_t raw = 0;
        if (!u32(raw)) return false;
        value = std::bit_cast<float>(raw);
        return true;
    }
    bool text(std::size_t length, std::string& value) {
        if (remaining() < length) return false;
        value.assign(reinterpret_cast<const char*>(bytes_.data() + offset_), length);
        offset_ += length;
        return true;
    }

  private:
    std::span<const std::uint8_t> bytes_;
    std::size_t offset_ = 0;
};

void putU32(std::vector<std::uint8_t>& out, std::uint32_t value) {
    for (int shift = 24; shift >= 0; shift -= 8)
        out.push_back(static_cast<std::uint8_t>((value >> shift) & 0xFF));
}

void putString(std::vector<std::uint8_t>& out, const std::string& text) {
    putU32(out, static_cast<std::uint32_t>(text.size()));
    out.insert(out.end(), text.begin(), text.end());
}

/// Size of the frame block after the names: frame time (16), count (1), the curves.
constexpr std::size_t kFrameBlockBytes = 16 + 1 + kLiveLinkCurveCount * 4;

LiveLinkPacket malformed(std::string problem) {
    LiveLinkPacket packet;
    packet.kind = LiveLinkPacket::Kind::Malformed;
    packet.problem = std::move(problem);
    return packet;
}

bool readName(BigEndianReader& reader, const char* what, std::string& value, std::string& problem) {
    std::int32_t length = 0;
    if (!reader.i32(length)) {
        problem = std::string("cut short in the ") + what + "'s length";
        return false;
    }
    if (length < 0 || static_cast<std::size_t>(length) > reader.remaining()) {
        problem = std::string("the ") + what + " is said to be " + std::to_string(length) +
                  " bytes, with " + std::to_string(reader.remaining()) + " left";
        return false;
    }
    return reader.text(static_cast<std::size_t>(length), value);
}

}  // namespace

const std::array<std::string_view, kLiveLinkCurveCount>& liveLinkCurveNames() {
    static const std::array<std::string_view, kLiveLinkCurveCount> names{
        "eyeBlinkLeft",
        "eyeLookDownLeft",
        "eyeLookInLeft",
        "eyeLookOutLeft",
        "eyeLookUpLeft",
        "eyeSquintLeft",
        "eyeWideLeft",
        "eyeBlinkRight",
        "eyeLookDownRight",
        "eyeLookInRight",
        "eyeLookOutRight",
        "eyeLookUpRight",
        "eyeSquintRight",
        "eyeWideRight",
        "jawForward",
        "jawLeft",
        "jawRight",
        "jawOpen",
        "mouthClose",
        "mouthFunnel",
        "mouthPucker",
        "mouthLeft",
        "mouthRight",
        "mouthSmileLeft",
        "mouthSmileRight",
        "mouthFrownLeft",
        "mouthFrownRight",
        "mouthDimpleLeft",
        "mouthDimpleRight",
        "mouthStretchLeft",
        "mouthStretchRight",
        "mouthRollLower",
        "mouthRollUpper",
        "mouthShrugLower",
        "mouthShrugUpper",
        "mouthPressLeft",
        "mouthPressRight",
        "mouthLowerDownLeft",
        "mouthLowerDownRight",
        "mouthUpperUpLeft",
        "mouthUpperUpRight",
        "browDownLeft",
        "browDownRight",
        "browInnerUp",
        "browOuterUpLeft",
        "browOuterUpRight",
        "cheekPuff",
        "cheekSquintLeft",
        "cheekSquintRight",
        "noseSneerLeft",
        "noseSneerRight",
        "tongueOut",
        "headYaw",
        "headPitch",
        "headRoll",
        "leftEyeYaw",
        "leftEyePitch",
        "leftEyeRoll",
        "rightEyeYaw",
        "rightEyePitch",
        "rightEyeRoll",
    };
    return names;
}

LiveLinkPacket decodeLiveLink(std::span<const std::uint8_t> datagram) {
    if (datagram.empty()) return malformed("empty datagram");
    if (datagram.size() > kLiveLinkMaxDatagram)
        return malformed(std::to_string(datagram.size()) + " bytes, over the " +
                         std::to_string(kLiveLinkMaxDatagram) + "-byte limit");
    BigEndianReader reader(datagram);
    std::uint8_t version = 0;
    reader.u8(version);
    if (version != kLiveLinkVersion)
        return malformed("packet version " + std::to_string(version) + ", not " +
                         std::to_string(kLiveLinkVersion));
    LiveLinkPacket packet;
    std::string problem;
    if (!readName(reader, "device id", packet.frame.device_id, problem) ||
        !readName(reader, "subject name", packet.frame.subject, problem))
        return malformed(problem);
    if (reader.remaining() == 0) {
        packet.kind = LiveLinkPacket::Kind::NoFace;
        return packet;
    }
    if (reader.remaining() < 17)
        return malformed("cut short in the frame time: " + std::to_string(reader.remaining()) +
                         " bytes after the names");
    LiveLinkFrame& frame = packet.frame;
    reader.i32(frame.frame_number);
    reader.f32(frame.sub_frame);
    reader.i32(frame.rate_numerator);
    reader.i32(frame.rate_denominator);
    std::uint8_t count = 0;
    reader.u8(count);
    if (count != kLiveLinkCurveCount)
        return malformed(std::to_string(count) + " curves, not " +
                         std::to_string(kLiveLinkCurveCount));
    if (reader.remaining() != kLiveLinkCurveCount * 4)
        return malformed(std::to_string(reader.remaining()) + " bytes of curves where " +
                         std::to_string(kLiveLinkCurveCount) + " curves take " +
                         std::to_string(kLiveLinkCurveCount * 4));
    if (frame.rate_denominator == 0)
        return malformed("frame rate " + std::to_string(frame.rate_numerator) + "/0");
    if (!std::isfinite(frame.sub_frame)) return malformed("the sub-frame is not a number");
    for (std::size_t i = 0; i < kLiveLinkCurveCount; ++i) {
        reader.f32(frame.curves[i]);
        if (!std::isfinite(frame.curves[i]))
            return malformed("curve " + std::to_string(i) + " (" +
                             std::string(liveLinkCurveNames()[i]) + ") is not a finite number");
    }
    packet.kind = LiveLinkPacket::Kind::Face;
    return packet;
}

void writeLiveLinkRecord(std::ostream& out, double seconds,
                         std::span<const std::uint8_t> datagram) {
    std::vector<std::uint8_t> header;
    const auto bits = std::bit_cast<std::uint64_t>(seconds);
    putU32(header, static_cast<std::uint32_t>(bits >> 32));
    putU32(header, static_cast<std::uint32_t>(bits & 0xFFFFFFFFu));
    putU32(header, static_cast<std::uint32_t>(datagram.size()));
    out.write(reinterpret_cast<const char*>(header.data()),
              static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(datagram.data()),
              static_cast<std::streamsize>(datagram.size()));
}

std::vector<std::uint8_t> encodeLiveLink(const LiveLinkFrame& frame, bool face) {
    std::vector<std::uint8_t> out;
    out.reserve(1 + 8 + frame.device_id.size() + frame.subject.size() + kFrameBlockBytes);
    out.push_back(kLiveLinkVersion);
    putString(out, frame.device_id);
    putString(out, frame.subject);
    if (!face) return out;
    putU32(out, std::bit_cast<std::uint32_t>(frame.frame_number));
    putU32(out, std::bit_cast<std::uint32_t>(frame.sub_frame));
    putU32(out, std::bit_cast<std::uint32_t>(frame.rate_numerator));
    putU32(out, std::bit_cast<std::uint32_t>(frame.rate_denominator));
    out.push_back(static_cast<std::uint8_t>(kLiveLinkCurveCount));
    for (float curve : frame.curves) putU32(out, std::bit_cast<std::uint32_t>(curve));
    return out;
}

}  // namespace facsimile::stream
