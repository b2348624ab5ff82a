// The protocol extensions without sockets: the wire grammar of hellos, accepts and timed frames;
// the player's rule for applying changes; the changes and keyframes encoders; the decoder; the
// Playback Controller's transition chain; and the fidelity measurement that `facsimile encode`
// reports, on synthetic tracks and on the real OpenFace clip.

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "skip.hpp"
#include "stream/encoding.hpp"
#include "stream/extension.hpp"
#include "stream/interpolation.hpp"
#include "stream/protocol.hpp"
#include "stream/source.hpp"
#include "track_fixture.hpp"

using namespace facsimile;
using stream::ExtensionPacket;
using stream::StreamMode;

namespace {

using Time = stream::Clock::time_point;
using Duration = stream::Clock::duration;

Duration ms(int value) {
    return std::chrono::milliseconds(value);
}

std::vector<stream::WireEvent> assemble(stream::Sender sender, std::string_view bytes) {
    stream::PacketAssembler assembler(sender);
    std::vector<stream::WireEvent> events = assembler.feed(bytes);
    assembler.finish(events);
    return events;
}

/// A one-channel (AU 12) track from values at 25 fps.
stream::AuTrack track12(const std::vector<float>& values) {
    stream::AuTrack track;
    track.channels = {{12, facs::Side::Both}};
    for (std::size_t i = 0; i < values.size(); ++i) {
        track.seconds.push_back(0.04 * static_cast<double>(i));
        track.values.push_back({values[i]});
    }
    return track;
}

std::vector<std::string> encodeAll(const stream::EncoderSettings& settings,
                                   const stream::AuTrack& track) {
    std::vector<std::string> packets;
    auto encoder = stream::makeEncoder(settings, track.channels);
    encoder->start({}, std::nullopt);
    for (std::size_t i = 0; i < track.frameCount(); ++i)
        encoder->push(track.seconds[i], track.values[i], packets);
    encoder->finish(packets);
    return packets;
}

std::string joined(const std::vector<std::string>& packets) {
    std::string text;
    for (const std::string& packet : packets) text += packet;
    return text;
}

std::filesystem::path realClip() {
    return std::filesystem::path(FACSIMILE_TEST_SHARED_DIR) / "fixtures" / "openface" /
           "facsvatar-demo-raw.csv";
}

}  // namespace

TEST_CASE("extension packets: hello, accept and timed frames read back as written") {
    CHECK(stream::helloPacket({StreamMode::Changes, StreamMode::Keyframes}) ==
          "{?changes,keyframes}");
    CHECK(stream::acceptPacket(StreamMode::Keyframes, 1.24) == "{=keyframes@1.24}");
    CHECK(stream::acceptPacket(StreamMode::Full, std::nullopt) == "{=full}");
    CHECK(stream::timedPacket(2.44, {{4, 0.3f, facs::Side::Both},
                                     {12, 0.4f, facs::Side::Both},
                                     {26, 0.0f, facs::Side::Both},
                                     {14, 1.0f, facs::Side::Left},
                                     {7, 0.05f, facs::Side::Right}}) ==
          "{@2.44,4:.3,12B,26:0,L14,R7:.05}");
    CHECK(stream::timedPacket(3.0, {}) == "{@3}");
    CHECK(stream::formatMilliseconds(0.0) == "0");
    CHECK(stream::formatMilliseconds(0.005) == "0.005");
    CHECK(stream::formatMilliseconds(19.5604) == "19.56");
    CHECK(stream::hundredthsToken(12, facs::Side::Both, 35) == "12:.35");
    CHECK(stream::hundredthsToken(12, facs::Side::Both, 80) == "12D");

    const auto server =
        assemble(stream::Sender::Server, "{=keyframes@1.2}{@2.44,4:.3,12B,26:0}{@3}");
    REQUIRE(server.size() == 3);
    CHECK(server[0].kind == stream::WireEvent::Kind::Extension);
    CHECK(server[0].extension.type == ExtensionPacket::Type::Accept);
    CHECK(server[0].extension.mode == StreamMode::Keyframes);
    CHECK(server[0].extension.seconds == doctest::Approx(1.2));
    CHECK_FALSE(server[0].isPacket());
    CHECK(server[1].extension.type == ExtensionPacket::Type::Timed);
    CHECK(server[1].isPacket());
    CHECK(server[1].extension.seconds == doctest::Approx(2.44));
    REQUIRE(server[1].extension.aus.size() == 3);
    CHECK(server[1].extension.aus[0].intensity == doctest::Approx(0.3f));
    CHECK(server[1].extension.aus[1].intensity == doctest::Approx(0.4f));
    CHECK(server[1].extension.aus[2].intensity == 0.0f);
    CHECK(server[2].extension.aus.empty());

    const auto client = assemble(stream::Sender::Client, "{? changes , keyframes,teleport }");
    REQUIRE(client.size() == 1);
    CHECK(client[0].kind == stream::WireEvent::Kind::Extension);
    CHECK(client[0].extension.modes ==
          std::vector<StreamMode>{StreamMode::Changes, StreamMode::Keyframes});
    CHECK(client[0].extension.unknown == std::vector<std::string>{"teleport"});
    CHECK_FALSE(client[0].isPacket());
}

TEST_CASE("extension packets from the wrong side or with bad bodies are errors") {
    auto only = [](stream::Sender sender, std::string_view bytes) {
        const auto events = assemble(sender, bytes);
        REQUIRE(events.size() == 1);
        return events.front();
    };
    const auto hello_from_server = only(stream::Sender::Server, "{?keyframes}");
    CHECK(hello_from_server.kind == stream::WireEvent::Kind::Error);
    CHECK(hello_from_server.error == stream::WireError::UnexpectedCode);
    const auto timed_from_client = only(stream::Sender::Client, "{@1,12}");
    CHECK(timed_from_client.error == stream::WireError::UnexpectedCode);

    const auto bad_time = only(stream::Sender::Server, "{@-1,12}");
    CHECK(bad_time.error == stream::WireError::BadPacket);
    CHECK(bad_time.reason.find("not a number of seconds") != std::string::npos);
    CHECK(bad_time.isPacket());  // acknowledged, so stop and wait goes on
    CHECK(only(stream::Sender::Server, "{@1e3}").error == stream::WireError::BadPacket);
    const auto bad_au = only(stream::Sender::Server, "{@1,99}");
    CHECK(bad_au.reason.find("AU 99 is not a FACS code") != std::string::npos);
    const auto twice = only(stream::Sender::Server, "{@1,12,L12:.3}");
    CHECK(twice.reason.find("appears twice") != std::string::npos);
    const auto mode = only(stream::Sender::Server, "{=teleport}");
    CHECK(mode.reason.find("unknown stream mode 'teleport'") != std::string::npos);
    CHECK(only(stream::Sender::Client, "{?,}").error == stream::WireError::BadPacket);
    // Paper packets are unchanged by the extension.
    CHECK(only(stream::Sender::Server, "{1,6,12,14}").kind == stream::WireEvent::Kind::Data);
}

TEST_CASE("the player's rule: a change replaces overlapping sides, 0 only removes") {
    std::vector<facs::AuActivation> state{{12, 0.5f, facs::Side::Both},
                                          {4, 0.3f, facs::Side::Both}};
    stream::applyChanges(state, {{12, 0.7f, facs::Side::Left}, {6, 0.2f, facs::Side::Both}});
    CHECK(facs::formatPacket({state}) == "{4:0.3,6A,L12:0.7}");
    stream::applyChanges(state, {{12, 0.4f, facs::Side::Right}, {4, 0.0f, facs::Side::Both}});
    CHECK(facs::formatPacket({state}) == "{6A,L12:0.7,R12B}");
    stream::applyChanges(state, {{12, 0.0f, facs::Side::Both}});
    CHECK(facs::formatPacket({state}) == "{6A}");
    stream::applyChanges(state, {{9, 0.0f, facs::Side::Left}});
    CHECK(facs::formatPacket({state}) == "{6A}");
}

TEST_CASE("frame times and tracks from sources") {
    const stream::StreamSource script =
        stream::parseScript("12\n4:0.3+L12\n{}\n", "s.txt", nullptr);
    CHECK_THROWS_WITH_AS(stream::frameTimes(script, std::nullopt),
                         doctest::Contains("give it a rate (--rate HZ)"), stream::SourceError);
    const stream::AuTrack track = stream::trackOf(script, stream::frameTimes(script, 4.0));
    REQUIRE(track.channels.size() == 3);
    CHECK(track.channels[0] == stream::AuChannel{4, facs::Side::Both});
    CHECK(track.channels[1] == stream::AuChannel{12, facs::Side::Both});
    CHECK(track.channels[2] == stream::AuChannel{12, facs::Side::Left});
    CHECK(track.seconds == std::vector<double>{0.0, 0.25, 0.5});
    CHECK(track.values[1] == std::vector<float>{0.3f, 0.0f, 1.0f});
    CHECK(track.values[2] == std::vector<float>{0.0f, 0.0f, 0.0f});
    CHECK(track.durationSeconds() == doctest::Approx(0.75));
}

TEST_CASE("changes: only quantised changes go out, and a gap is held, not ramped") {
    stream::EncoderSettings settings;
    settings.mode = StreamMode::Changes;
    settings.step_hundredths = 5;
    const stream::AuTrack track = track12({0.5f, 0.51f, 0.49f, 0.5f, 0.71f, 0.0f});
    const std::vector<std::string> packets = encodeAll(settings, track);
    CHECK(packets ==
          std::vector<std::string>{"{@0,12:.5}", "{@0.12}", "{@0.16,12:.7}", "{@0.2,12:0}"});
    const stream::Fidelity fidelity =
        stream::measureFidelity(track, "{=changes}" + joined(packets), ms(40));
    CHECK(fidelity.samples == 6);
    CHECK(fidelity.max_abs_error == doctest::Approx(0.01).epsilon(1e-3));
}

TEST_CASE("keyframes: a ramp needs only its ends, a step needs a key frame, misses stay bounded") {
    stream::EncoderSettings settings;
    settings.mode = StreamMode::Keyframes;
    settings.tolerance = 0.05;
    settings.max_interval = 10.0;
    std::vector<float> ramp;
    for (int i = 0; i <= 10; ++i) ramp.push_back(0.08f * static_cast<float>(i));
    const std::vector<std::string> ramp_packets = encodeAll(settings, track12(ramp));
    CHECK(ramp_packets == std::vector<std::string>{"{@0}", "{@0.4,12D}"});

    // Up and down again: the peak must be a key frame, or the interpolation cuts the corner.
    const stream::AuTrack peak =
        track12({0.0f, 0.25f, 0.5f, 0.75f, 1.0f, 0.75f, 0.5f, 0.25f, 0.0f});
    const std::vector<std::string> peak_packets = encodeAll(settings, peak);
    CHECK(peak_packets == std::vector<std::string>{"{@0}", "{@0.16,12}", "{@0.32,12:0}"});

    // The longest gap is max_interval, even when nothing moves.
    settings.max_interval = 0.1;
    const std::vector<std::string> still =
        encodeAll(settings, track12(std::vector<float>(8, 0.3f)));
    CHECK(still ==
          std::vector<std::string>{"{@0,12:.3}", "{@0.08}", "{@0.16}", "{@0.24}", "{@0.28}"});

    // Whatever the input, the player never misses by more than the tolerance.
    std::vector<float> noise;
    std::uint32_t state = 12345;
    for (int i = 0; i < 400; ++i) {
        state = state * 1664525u + 1013904223u;
        noise.push_back(static_cast<float>(state >> 8) / static_cast<float>(1u << 24));
    }
    settings.max_interval = 1.0;
    for (double tolerance : {0.02, 0.1, 0.3}) {
        settings.tolerance = tolerance;
        const stream::AuTrack track = track12(noise);
        const auto packets = encodeAll(settings, track);
        const stream::Fidelity fidelity =
            stream::measureFidelity(track, "{=keyframes}" + joined(packets), ms(40));
        CHECK(fidelity.max_abs_error <= tolerance + 1e-5);
    }
}

TEST_CASE("an encoder that starts mid-stream sends only what differs from the player's set") {
    stream::EncoderSettings settings;
    settings.mode = StreamMode::Changes;
    const stream::AuTrack track = track12({0.5f, 0.7f});
    auto encoder = stream::makeEncoder(settings, track.channels);
    encoder->start({{12, 0.5f, facs::Side::Both}}, 1.0);
    std::vector<std::string> packets;
    encoder->push(1.04, std::vector<float>{0.5f}, packets);
    CHECK(packets.empty());
    encoder->push(1.08, std::vector<float>{0.7f}, packets);
    CHECK(packets == std::vector<std::string>{"{@1.04}", "{@1.08,12:.7}"});
    CHECK_THROWS_AS(stream::makeEncoder({}, track.channels), std::invalid_argument);
}

TEST_CASE(
    "both sides and one side of an AU never share a frame, and the player's set stays exact") {
    const stream::StreamSource script =
        stream::parseScript("12\nL12:0.5\nL12:0.5+R12:0.2\n12:0.3\n{}\n", "sides.txt", nullptr);
    const stream::AuTrack track = stream::trackOf(script, stream::frameTimes(script, 25.0));
    for (StreamMode mode : {StreamMode::Changes, StreamMode::Keyframes}) {
        stream::EncoderSettings settings;
        settings.mode = mode;
        settings.tolerance = 0.01;
        const std::vector<std::string> packets = encodeAll(settings, track);
        const std::string bytes =
            "{=" + std::string(stream::streamModeName(mode)) + "}" + joined(packets);
        for (const stream::WireEvent& event : assemble(stream::Sender::Server, bytes))
            CHECK_MESSAGE(event.kind == stream::WireEvent::Kind::Extension, event.reason);
        CHECK(stream::measureFidelity(track, bytes, ms(40)).max_abs_error < 1e-6);
    }
}

TEST_CASE("the decoder: paper packets at Player Speed, timed frames by their times") {
    stream::StreamDecoder decoder(ms(250));
    const auto paper = decoder.paper(facs::parseExpression("{1,6,12,14}"));
    CHECK(paper.duration == ms(250));
    CHECK(paper.aus.size() == 4);
    ExtensionPacket timed;
    timed.type = ExtensionPacket::Type::Timed;
    timed.seconds = 0.5;
    timed.aus = {{6, 0.0f, facs::Side::Both}};
    CHECK_THROWS_WITH_AS(decoder.timed(timed), doctest::Contains("has not accepted"),
                         stream::DecodeError);
    ExtensionPacket accept;
    accept.type = ExtensionPacket::Type::Accept;
    accept.mode = StreamMode::Keyframes;
    accept.seconds = 0.2;
    decoder.accept(accept);
    CHECK(decoder.mode() == StreamMode::Keyframes);
    CHECK_THROWS_AS(decoder.accept(accept), stream::DecodeError);
    const auto first = decoder.timed(timed);
    CHECK(first.duration == ms(300));
    CHECK(facs::formatPacket({first.aus}) == "{1,12,14}");
    timed.seconds = 1.5;
    timed.aus = {};
    CHECK(decoder.timed(timed).duration == ms(1000));
    timed.seconds = 1.0;
    CHECK_THROWS_WITH_AS(decoder.timed(timed), doctest::Contains("before the previous one"),
                         stream::DecodeError);
}

TEST_CASE("the transition chain: back to back, late advances catch up, 0 jumps") {
    stream::TransitionChain chain(1);
    std::vector<stream::Transition> keys{{{1.0f}, ms(100)}, {{0.0f}, ms(200)}, {{0.5f}, ms(0)}};
    std::size_t next = 0;
    const stream::TransitionChain::NextKeyFrame pull = [&]() -> std::optional<stream::Transition> {
        if (next >= keys.size()) return std::nullopt;
        return keys[next++];
    };
    std::vector<double> ends;
    const stream::TransitionChain::Reached reached = [&](Time start, Time end, Time) {
        ends.push_back(std::chrono::duration<double>(end - start).count());
    };
    const Time t0{};
    chain.advance(t0, pull, reached);
    CHECK(chain.interpolating());
    chain.advance(t0 + ms(50), pull, reached);
    CHECK(chain.values()[0] == doctest::Approx(0.5f));
    CHECK(chain.progress() == doctest::Approx(0.5));
    // 250 ms: the first transition ended at 100, the second began there and is 3/4 through.
    chain.advance(t0 + ms(250), pull, reached);
    CHECK(chain.values()[0] == doctest::Approx(0.25f));
    CHECK(ends.size() == 1);
    // Late: the second ends at 300 and the third (0 ms) completes at once.
    chain.advance(t0 + ms(1000), pull, reached);
    CHECK(chain.values()[0] == 0.5f);
    CHECK_FALSE(chain.interpolating());
    CHECK(ends == std::vector<double>{0.1, 0.2, 0.0});
    keys.push_back({{1.0f, 2.0f}, ms(10)});
    CHECK_THROWS_AS(chain.advance(t0 + ms(1001), pull, reached), std::invalid_argument);
}

TEST_CASE("the paper's full stream at the source's rate plays back exactly") {
    const stream::AuTrack track = track12({0.1f, 0.9f, 0.3f, 0.0f, 0.6f});
    const stream::StreamSource source = sourceOfTrack(track);
    stream::EncoderSettings settings;
    const stream::EncodingReport report = stream::encodeStream(source, track, settings);
    CHECK(report.data_packets == 5);
    CHECK(report.control_packets == 1);  // {-2}
    CHECK(report.bytes() == source.totalBytes() + 4);
    CHECK(report.fidelity.max_abs_error < 1e-6);
    CHECK(report.bitsPerSecond() == doctest::Approx(8.0 * report.bytes() / 0.2));
    CHECK(report.bitsPerSecondWithOverhead(40) ==
          doctest::Approx(8.0 * (report.bytes() + 40.0 * 6) / 0.2));
    // A player at another speed would not follow the source; the measurement says so.
    const stream::Fidelity slow = stream::measureFidelity(track, report.server_bytes, ms(80));
    CHECK(slow.max_abs_error > 0.1);
}

TEST_CASE("the real clip: keyframes under 2 kbit/s with a mean miss under 0.05") {
    if (!std::filesystem::exists(realClip())) {
        facsimile::test::skip(realClip().string() + " is absent");
        return;
    }
    const stream::StreamSource source = stream::loadSource(realClip(), nullptr);
    const stream::AuTrack track = stream::trackOf(source, stream::frameTimes(source, std::nullopt));
    CHECK(track.frameCount() == 490);
    stream::EncoderSettings settings;
    const stream::EncodingReport full = stream::encodeStream(source, track, settings);
    settings.mode = StreamMode::Changes;
    const stream::EncodingReport changes = stream::encodeStream(source, track, settings);
    settings.mode = StreamMode::Keyframes;
    settings.tolerance = 0.1;
    const stream::EncodingReport keyframes = stream::encodeStream(source, track, settings);
    CHECK(full.bytes() == source.totalBytes() + 4);
    CHECK(changes.bitsPerSecond() < full.bitsPerSecond());
    CHECK(changes.fidelity.max_abs_error <= 0.01 + 1e-5);
    CHECK(keyframes.bitsPerSecond() <= 2000.0);
    CHECK(keyframes.fidelity.mean_abs_error <= 0.05);
    CHECK(keyframes.fidelity.max_abs_error <= 0.1 + 1e-5);
    CHECK(keyframes.max_key_interval_seconds <= settings.max_interval + 1e-9);
}
