// Issue #16 without sockets: the live predictor's hold and extrapolation; the live encoder's bound
// at every frame, decoded through the player's own decoder; causality (frames fed one at a time,
// each packet at its frame's time, a prefix of the source giving a prefix of the stream); the
// modelled glass-to-glass delay of every mode; and the goal on the real OpenFace clip.

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "skip.hpp"
#include "stream/encoding.hpp"
#include "stream/extension.hpp"
#include "stream/frame_source.hpp"
#include "stream/live_prediction.hpp"
#include "stream/nats_publisher.hpp"
#include "stream/playback_model.hpp"
#include "stream/protocol.hpp"
#include "stream/source.hpp"
#include "track_fixture.hpp"

using namespace facsimile;
using stream::StreamMode;

namespace {

/// Two channels (AU 12, AU 26) at 25 fps: a smile that ramps up and down, a jaw that steps.
stream::AuTrack rampAndStepTrack(std::size_t frames = 100) {
    stream::AuTrack track;
    track.channels = {{12, facs::Side::Both}, {26, facs::Side::Both}};
    for (std::size_t i = 0; i < frames; ++i) {
        const double t = 0.04 * static_cast<double>(i);
        track.seconds.push_back(t);
        const float smile = static_cast<float>(0.5 + 0.45 * std::sin(t * 2.1));
        const float jaw = (i / 17) % 2 == 1 ? 0.8f : 0.1f;
        track.values.push_back({smile, jaw});
    }
    return track;
}

stream::ExtensionPacket acceptOfLive() {
    stream::ExtensionPacket accept;
    accept.type = stream::ExtensionPacket::Type::Accept;
    accept.mode = StreamMode::Live;
    return accept;
}

stream::EncoderSettings liveEncoding(double tolerance) {
    stream::EncoderSettings settings;
    settings.mode = StreamMode::Live;
    settings.tolerance = tolerance;
    return settings;
}

std::filesystem::path liveModeClip() {
    return std::filesystem::path(FACSIMILE_TEST_SHARED_DIR) / "fixtures" / "openface" /
           "facsvatar-demo-raw.csv";
}

}  // namespace

TEST_CASE("the live predictor holds a step and extends a steady line, for at most its horizon") {
    stream::LivePredictor predictor;
    CHECK(predictor.valueAt(12, facs::Side::Both, 1.0) == 0.0f);
    // A steady rise: by the third sample the line predicted it better than holding.
    predictor.receive(0.0, {{12, 0.1f, facs::Side::Both}});
    predictor.receive(0.1, {{12, 0.2f, facs::Side::Both}});
    CHECK(predictor.valueAt(12, facs::Side::Both, 0.15) == doctest::Approx(0.2));  // held
    predictor.receive(0.2, {{12, 0.3f, facs::Side::Both}});
    CHECK(predictor.moving(0.25));
    CHECK(predictor.valueAt(12, facs::Side::Both, 0.25) == doctest::Approx(0.35));
    const double horizon = stream::LivePredictor::kHorizonSeconds;
    CHECK(predictor.valueAt(12, facs::Side::Both, 0.2 + horizon + 1.0) ==
          doctest::Approx(0.3 + horizon));
    CHECK_FALSE(predictor.moving(0.2 + horizon + 0.01));
    // A step the line would overshoot: held from then on.
    predictor.receive(0.3, {{12, 0.9f, facs::Side::Both}});
    predictor.receive(0.4, {{12, 0.9f, facs::Side::Both}});
    CHECK(predictor.valueAt(12, facs::Side::Both, 0.5) == doctest::Approx(0.9));
    CHECK_FALSE(predictor.moving(0.45));
    // Clamped to 0..1, and a both-sides sample replaces the one-side units.
    predictor.receive(0.5, {{7, 0.5f, facs::Side::Left}});
    predictor.receive(0.6, {{7, 0.5f, facs::Side::Both}});
    CHECK(predictor.valueAt(7, facs::Side::Left, 0.6) == 0.0f);
    CHECK(predictor.at(0.6) == std::vector<facs::AuActivation>{{7, 0.5f, facs::Side::Both},
                                                               {12, 0.9f, facs::Side::Both}});
}

TEST_CASE(
    "live: the player's own decoder is within the tolerance at every frame, frames one by one") {
    const stream::AuTrack track = rampAndStepTrack();
    for (double tolerance : {0.02, 0.05, 0.1, 0.2}) {
        CAPTURE(tolerance);
        auto encoder = stream::makeEncoder(liveEncoding(tolerance), track.channels);
        encoder->start({}, std::nullopt);
        stream::StreamDecoder decoder(std::chrono::milliseconds(1));
        decoder.accept(acceptOfLive());
        std::size_t packets = 0;
        for (std::size_t i = 0; i < track.frameCount(); ++i) {
            std::vector<std::string> out;
            encoder->push(track.seconds[i], track.values[i], out);
            // Causal: whatever the frame needs leaves now, stamped with the frame's own time.
            for (const std::string& packet : out) {
                const stream::ExtensionPacket timed = stream::parseExtensionBody(
                    std::string_view(packet).substr(1, packet.size() - 2));
                REQUIRE(timed.seconds);
                CHECK(*timed.seconds == doctest::Approx(track.seconds[i]).epsilon(1e-9));
                decoder.timed(timed);
                ++packets;
            }
            for (std::size_t c = 0; c < track.channels.size(); ++c)
                CHECK(std::abs(decoder.predictor().valueAt(
                                   track.channels[c].au, track.channels[c].side, track.seconds[i]) -
                               track.values[i][c]) <= tolerance + 1e-6);
        }
        std::vector<std::string> rest;
        encoder->finish(rest);
        CHECK(rest.empty());  // nothing is owed at the end: nothing waited
        CHECK(packets < track.frameCount());
    }
}

TEST_CASE("live: a prefix of the source gives a prefix of the stream (no packet waits for later)") {
    const stream::AuTrack track = rampAndStepTrack(80);
    auto encodePrefix = [&](std::size_t frames) {
        auto encoder = stream::makeEncoder(liveEncoding(0.05), track.channels);
        encoder->start({}, std::nullopt);
        std::vector<std::string> out;
        for (std::size_t i = 0; i < frames; ++i)
            encoder->push(track.seconds[i], track.values[i], out);
        return out;
    };
    const std::vector<std::string> whole = encodePrefix(track.frameCount());
    for (std::size_t frames : {1u, 10u, 33u, 60u}) {
        const std::vector<std::string> prefix = encodePrefix(frames);
        REQUIRE(prefix.size() <= whole.size());
        CHECK(std::equal(prefix.begin(), prefix.end(), whole.begin()));
    }
}

TEST_CASE("live: a packet at most every max interval, and bad settings name the problem") {
    stream::AuTrack still;
    still.channels = {{12, facs::Side::Both}};
    for (int i = 0; i < 100; ++i) {
        still.seconds.push_back(0.04 * i);
        still.values.push_back({0.5f});
    }
    stream::EncoderSettings settings = liveEncoding(0.1);
    settings.max_interval = 0.5;
    const stream::EncodingReport report =
        stream::encodeStream(sourceOfTrack(still), still, settings);
    CHECK(report.max_key_interval_seconds <= 0.5 + 1e-9);
    CHECK(report.data_packets >= 7);  // 3.96 s in gaps of at most 0.5 s
    CHECK(report.fidelity.max_abs_error <= 0.01 + 1e-6);

    settings.tolerance = 0.005;  // under half the 0.02 step
    const std::vector<stream::ServerProblem> problems = stream::validate(settings);
    REQUIRE(problems.size() == 1);
    CHECK(problems.front().field == stream::ServerField::Tolerance);
    CHECK(problems.front().message.find("below half the quantisation step 0.02") !=
          std::string::npos);
    CHECK_THROWS_WITH_AS(stream::makeEncoder(settings), doctest::Contains("tolerance 0.005"),
                         std::invalid_argument);
}

TEST_CASE("the modelled delay: live shows a frame at once, keyframes a gap later, full a frame") {
    const stream::AuTrack track = rampAndStepTrack();
    const stream::StreamSource source = sourceOfTrack(track);
    stream::EncoderSettings settings;
    settings.tolerance = 0.05;
    const stream::EncodingReport full = stream::encodeStream(source, track, settings);
    settings.mode = StreamMode::Keyframes;
    const stream::EncodingReport keyframes = stream::encodeStream(source, track, settings);
    settings.mode = StreamMode::Live;
    const stream::EncodingReport live = stream::encodeStream(source, track, settings);
    for (const stream::EncodingReport* report : {&full, &keyframes, &live}) {
        CAPTURE(stream::streamModeName(report->settings.mode));
        CHECK(report->latency.unreached == 0);
        CHECK(report->latency.frames == track.frameCount());
        CHECK(report->latency.p50_seconds <= report->latency.p95_seconds);
        CHECK(report->latency.p95_seconds <= report->latency.max_seconds);
    }
    // The paper's player reaches each frame within one transition (Player Speed = 40 ms).
    CHECK(full.latency.max_seconds <= 0.04 + 1e-9);
    CHECK(full.latency.max_seconds > 0.0);
    // Live: shown on arrival, which (no network) is the frame's own time.
    CHECK(live.latency.max_seconds == 0.0);
    // Keyframes: a key leaves a frame late and is played over the gap before it.
    CHECK(keyframes.latency.p95_seconds > 0.04);
    CHECK(keyframes.latency.max_seconds <= settings.max_interval + 0.04 + 0.04 + 1e-9);
}

TEST_CASE("measurePlayback: a stream that arrives later is shown that much later") {
    const stream::AuTrack track = rampAndStepTrack(50);
    auto encoder = stream::makeEncoder(liveEncoding(0.05), track.channels);
    encoder->start({}, std::nullopt);
    std::vector<std::string> packets{stream::acceptPacket(StreamMode::Live, std::nullopt)};
    std::vector<double> sent{0.0};
    for (std::size_t i = 0; i < track.frameCount(); ++i) {
        const std::size_t before = packets.size();
        encoder->push(track.seconds[i], track.values[i], packets);
        sent.resize(packets.size(), track.seconds[i]);
        CHECK(packets.size() >= before);
    }
    std::vector<double> late = sent;
    for (double& seconds : late) seconds += 0.025;
    const auto on_time = stream::measurePlayback(track, stream::arrivalsOf(packets, sent), 0.0,
                                                 std::chrono::milliseconds(40), 0.05);
    const auto delayed = stream::measurePlayback(track, stream::arrivalsOf(packets, late), 0.0,
                                                 std::chrono::milliseconds(40), 0.05);
    CHECK(on_time.latency.max_seconds == 0.0);
    CHECK(delayed.latency.p50_seconds <= 0.025 + 1e-9);
    CHECK(delayed.latency.max_seconds == doctest::Approx(0.025).epsilon(0.05));
    // With its constant delay taken out, the late stream is as faithful as the one on time.
    CHECK(delayed.fidelity.max_abs_error <= 0.05 + 1e-6);
    CHECK(delayed.fidelity.mean_abs_error == doctest::Approx(on_time.fidelity.mean_abs_error));
}

TEST_CASE("the real clip, live: p95 delay within a frame, under 2 kbit/s, mean miss under 0.05") {
    if (!std::filesystem::exists(liveModeClip())) {
        facsimile::test::skip(liveModeClip().string() + " is absent");
        return;
    }
    const stream::StreamSource source = stream::loadSource(liveModeClip(), nullptr);
    const stream::AuTrack track = stream::trackOf(source, stream::frameTimes(source, std::nullopt));
    const double frame = track.frameInterval();
    stream::EncoderSettings settings = liveEncoding(0.15);
    const stream::EncodingReport live = stream::encodeStream(source, track, settings);
    CHECK(live.latency.unreached == 0);
    CHECK(live.latency.p95_seconds <= frame);
    CHECK(live.bitsPerSecond() <= 2000.0);
    CHECK(live.fidelity.mean_abs_error <= 0.05);
    CHECK(live.fidelity.max_abs_error <= 0.15 + 1e-5);
    settings.mode = StreamMode::Keyframes;
    const stream::EncodingReport keyframes = stream::encodeStream(source, track, settings);
    CHECK(keyframes.latency.p95_seconds > 4 * frame);  // what live removes
}

TEST_CASE("live is refused for NATS publishing, whose subscribers do not predict") {
    stream::NatsPublisherSettings publishing;
    publishing.encoding = liveEncoding(0.1);
    publishing.rate_hz = 25.0;
    stream::StreamSource source = stream::parseScript("12\n26\n", "script.txt", nullptr);
    CHECK_THROWS_WITH_AS(
        stream::NatsPublisher(std::make_shared<stream::RecordedSource>(std::move(source)),
                              stream::parseNatsAddress("nats://127.0.0.1:4222/face.live"),
                              publishing, {}),
        doctest::Contains("the live mode is for players connected to the server itself"),
        std::invalid_argument);
}
