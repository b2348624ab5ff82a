#include "facs/idle_motion.hpp"

#include <algorithm>
#include <cmath>

namespace facsimile::facs {
namespace {

constexpr double kTau = 6.283185307179586;

/// A well-mixed 32-bit hash (the finaliser of MurmurHash3), for a repeatable pseudo-random offset.
std::uint32_t mix(std::uint32_t x) {
    x ^= x >> 16;
    x *= 0x85ebca6bu;
    x ^= x >> 13;
    x *= 0xc2b2ae35u;
    x ^= x >> 16;
    return x;
}

/// 0 open .. 1 shut at `t` seconds into a blink: a fast close (40%) and a slower open.
double blinkShape(double t) {
    const double d = IdleMotion::kBlinkSeconds;
    if (t < 0.0 || t > d) return 0.0;
    const double close = 0.4 * d;
    const double x = t < close ? t / close : 1.0 - (t - close) / (d - close);
    return x * x * (3.0 - 2.0 * x);
}

}  // namespace

IdleMotion::IdleMotion(const face::Rig& rig, const AuLibrary& library, std::uint32_t seed)
    : seed_(seed) {
    for (std::size_t c = 0; c < rig.channelCount(); ++c) {
        const face::Channel& channel = rig.channel(c);
        if (channel.kind == face::ChannelKind::Head &&
            channel.motion.axis != face::RigidMotion::Axis::Forward)
            head_.push_back({c, channel.motion.axis, channel.motion.amount});
    }
    if (const AuEntry* blink = library.find(45)) {
        for (const auto& [name, value] : blink->muscles)
            if (auto index = rig.channelIndex(name)) blink_.emplace_back(*index, value);
    }
}

IdleMotion::Sway IdleMotion::sway(double seconds) const {
    const double phase = static_cast<double>(mix(seed_) % 1000) / 1000.0 * kTau;
    auto wave = [&](double a1, double f1, double a2, double f2, double offset) {
        return a1 * std::sin(kTau * f1 * seconds + phase + offset) +
               a2 * std::sin(kTau * f2 * seconds + 2.0 * phase + offset);
    };
    return Sway{wave(1.6, 0.071, 0.7, 0.173, 0.0), wave(1.0, 0.053, 0.5, 0.131, 1.3),
                wave(0.8, 0.043, 0.4, 0.197, 2.1)};
}

double IdleMotion::blinkClosure(double seconds) const {
    if (seconds < 0.0) return 0.0;
    const auto slot = static_cast<std::int64_t>(std::floor(seconds / kBlinkSlotSeconds));
    double closure = 0.0;
    // A blink late in the previous slot may still be under way.
    for (std::int64_t k = std::max<std::int64_t>(0, slot - 1); k <= slot; ++k) {
        const std::uint32_t h = mix(seed_ ^ mix(static_cast<std::uint32_t>(k) * 0x9e3779b9u));
        const double start = static_cast<double>(k) * kBlinkSlotSeconds +
                             static_cast<double>(h % 10000) / 10000.0 * kBlinkSlotSeconds;
        closure = std::max(closure, blinkShape(seconds - start));
    }
    return closure;
}

void IdleMotion::apply(double seconds, std::span<float> activations) const {
    const bool head_active = std::any_of(head_.begin(), head_.end(), [&](const HeadChannel& h) {
        return h.index < activations.size() && activations[h.index] != 0.0f;
    });
    if (!head_active) {
        const Sway s = sway(seconds);
        for (const HeadChannel& h : head_) {
            if (h.index >= activations.size()) continue;
            const double wanted = h.axis == face::RigidMotion::Axis::Yaw     ? s.yaw
                                  : h.axis == face::RigidMotion::Axis::Pitch ? s.pitch
                                                                             : s.roll;
            // Only the channel whose direction the sway takes now: value / amount > 0.
            const double value = wanted / static_cast<double>(h.amount);
            if (value > 0.0) activations[h.index] = static_cast<float>(std::min(value, 1.0));
        }
    }
    const bool blinking = std::any_of(blink_.begin(), blink_.end(), [&](const auto& b) {
        return b.first < activations.size() && activations[b.first] >= 0.5f * b.second;
    });
    if (blinking) return;
    const double closure = blinkClosure(seconds);
    if (closure <= 0.0) return;
    for (const auto& [index, full] : blink_) {
        if (index >= activations.size()) continue;
        activations[index] = std::max(activations[index], static_cast<float>(closure * full));
    }
}

}  // namespace facsimile::facs
