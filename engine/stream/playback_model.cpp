#include "stream/playback_model.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace facsimile::stream {
namespace {

/// The face is sampled this often; delays are whole steps.
constexpr double kStepSeconds = 0.001;
/// Arrival and due times that differ by less than this are the same moment (sums of doubles).
constexpr double kSameMoment = 1e-9;

Clock::time_point onClock(double seconds) {
    return Clock::time_point{} +
           std::chrono::round<Clock::duration>(std::chrono::duration<double>(seconds));
}

double percentileOf(std::vector<double> values, double share) {
    if (values.empty()) return 0.0;
    const auto rank =
        static_cast<std::size_t>(share * static_cast<double>(values.size() - 1) + 0.5);
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank),
                     values.end());
    return values[rank];
}

}  // namespace

PlayedFace::PlayedFace(std::vector<AuChannel> channels, Clock::duration paper_duration)
    : channels_(std::move(channels)),
      decoder_(paper_duration),
      chain_(channels_.size()),
      values_(channels_.size(), 0.0f) {}

void PlayedFace::receive(const WireEvent& event, double arrival_seconds) {
    auto valuesOf = [&](const std::vector<facs::AuActivation>& aus) {
        return channelValues(channels_, aus);
    };
    switch (event.kind) {
        case WireEvent::Kind::Error:
            throw DecodeError(event.reason);
        case WireEvent::Kind::Control:
            return;
        case WireEvent::Kind::Data: {
            StreamDecoder::KeyFrame key = decoder_.paper(event.expression);
            waiting_.push_back({{valuesOf(key.aus), key.duration}, arrival_seconds});
            return;
        }
        case WireEvent::Kind::Extension:
            break;
    }
    if (event.extension.type == ExtensionPacket::Type::Accept) {
        decoder_.accept(event.extension);
        return;
    }
    if (event.extension.type != ExtensionPacket::Type::Timed)
        throw DecodeError("a hello from the server: " + event.text);
    StreamDecoder::KeyFrame key = decoder_.timed(event.extension);
    if (decoder_.mode() == StreamMode::Live) {
        const double offset = arrival_seconds - key.seconds.value_or(0.0);
        live_offset_ = live_offset_ ? std::min(*live_offset_, offset) : offset;
        return;
    }
    waiting_.push_back({{valuesOf(key.aus), key.duration}, arrival_seconds});
}

const std::vector<float>& PlayedFace::at(double now_seconds) {
    if (live_offset_) {
        const double source = now_seconds - *live_offset_;
        for (std::size_t c = 0; c < channels_.size(); ++c)
            values_[c] = decoder_.predictor().valueAt(channels_[c].au, channels_[c].side, source);
        return values_;
    }
    const TransitionChain::NextKeyFrame next = [&]() -> std::optional<Transition> {
        if (next_waiting_ >= waiting_.size() ||
            waiting_[next_waiting_].arrival > now_seconds + kSameMoment)
            return std::nullopt;
        return std::move(waiting_[next_waiting_++].transition);
    };
    chain_.advance(onClock(now_seconds), next, {});
    values_ = chain_.values();
    return values_;
}

Playback measurePlayback(const AuTrack& track, const std::vector<Arrival>& arrivals,
                         double frame_zero_seconds, Clock::duration paper_duration,
                         double tolerance) {
    Playback playback;
    const std::size_t width = track.channels.size();
    if (track.frameCount() == 0 || width == 0) return playback;
    auto due = [&](std::size_t frame) {
        return frame_zero_seconds + track.seconds[frame] - track.seconds.front();
    };
    const double start = std::min(frame_zero_seconds,
                                  arrivals.empty() ? frame_zero_seconds : arrivals.front().seconds);
    const double end = due(track.frameCount() - 1) + Latency::kSearchSeconds;
    const auto steps = static_cast<std::size_t>(std::ceil((end - start) / kStepSeconds)) + 1;

    // The face at every step, as a player sampling every millisecond would show it.
    PlayedFace face(track.channels, paper_duration);
    std::vector<float> shown(steps * width);
    std::size_t next_arrival = 0;
    for (std::size_t k = 0; k < steps; ++k) {
        const double now = start + static_cast<double>(k) * kStepSeconds;
        while (next_arrival < arrivals.size() &&
               arrivals[next_arrival].seconds <= now + kSameMoment) {
            face.receive(arrivals[next_arrival].event, arrivals[next_arrival].seconds);
            ++next_arrival;
        }
        const std::vector<float>& values = face.at(now);
        std::copy(values.begin(), values.end(),
                  shown.begin() + static_cast<std::ptrdiff_t>(k * width));
    }
    auto stepAt = [&](double seconds) {
        return static_cast<std::size_t>(
            std::max(0.0, std::ceil((seconds - start) / kStepSeconds - kSameMoment)));
    };
    auto missAt = [&](std::size_t k, std::size_t frame) {
        double miss = 0.0;
        for (std::size_t c = 0; c < width; ++c)
            miss = std::max(
                miss, std::abs(static_cast<double>(shown[k * width + c]) - track.values[frame][c]));
        return miss;
    };

    std::vector<double> delays;
    for (std::size_t i = 0; i < track.frameCount(); ++i) {
        const std::size_t first = stepAt(due(i));
        const std::size_t last = std::min(
            steps - 1, first + static_cast<std::size_t>(Latency::kSearchSeconds / kStepSeconds));
        std::optional<std::size_t> reached;
        for (std::size_t k = first; k <= last && !reached; ++k)
            if (missAt(k, i) <= tolerance + kSameMoment) reached = k;
        if (!reached) {
            ++playback.latency.unreached;
            continue;
        }
        delays.push_back(
            std::max(0.0, start + static_cast<double>(*reached) * kStepSeconds - due(i)));
    }
    playback.latency.frames = delays.size();
    playback.latency.p50_seconds = percentileOf(delays, 0.5);
    playback.latency.p95_seconds = percentileOf(delays, 0.95);
    playback.latency.max_seconds =
        delays.empty() ? 0.0 : *std::max_element(delays.begin(), delays.end());

    // The error with the face's constant delay taken out: frame i compared at its due time plus
    // the one delay, between 0 and the largest measured, at which the mean error is smallest.
    auto errorsAt = [&](std::size_t offset_steps) {
        std::vector<double> errors;
        errors.reserve(track.frameCount() * width);
        for (std::size_t i = 0; i < track.frameCount(); ++i) {
            const std::size_t k = std::min(steps - 1, stepAt(due(i)) + offset_steps);
            for (std::size_t c = 0; c < width; ++c)
                errors.push_back(
                    std::abs(static_cast<double>(shown[k * width + c]) - track.values[i][c]));
        }
        return errors;
    };
    const auto most = static_cast<std::size_t>(
        std::ceil(playback.latency.max_seconds / kStepSeconds - kSameMoment));
    std::size_t best = 0;
    double best_sum = -1.0;
    for (std::size_t offset = 0; offset <= most; ++offset) {
        double sum = 0.0;
        for (double error : errorsAt(offset)) sum += error;
        if (best_sum < 0.0 || sum < best_sum - kSameMoment) {
            best_sum = sum;
            best = offset;
        }
    }
    playback.aligned_delay_seconds = static_cast<double>(best) * kStepSeconds;
    std::vector<double> errors = errorsAt(best);
    playback.fidelity = summariseErrors(std::move(errors));
    return playback;
}

std::vector<Arrival> arrivalsOf(const std::vector<std::string>& packets,
                                const std::vector<double>& sent_seconds) {
    std::vector<Arrival> arrivals;
    PacketAssembler assembler(Sender::Server);
    for (std::size_t i = 0; i < packets.size() && i < sent_seconds.size(); ++i) {
        std::vector<WireEvent> events = assembler.feed(packets[i]);
        for (WireEvent& event : events) arrivals.push_back({std::move(event), sent_seconds[i]});
    }
    std::vector<WireEvent> rest;
    assembler.finish(rest);
    for (WireEvent& event : rest)
        arrivals.push_back({std::move(event), sent_seconds.empty() ? 0.0 : sent_seconds.back()});
    return arrivals;
}

}  // namespace facsimile::stream
