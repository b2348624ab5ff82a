// `facsimile encode SOURCE --mode full|changes|keyframes|live`: what a stream would cost on the
// wire in one of the four modes, how faithfully the remote player would reproduce it (its own
// decoder and interpolation or live prediction, against the source at the source's frame times),
// and how far behind the source its face would be (the modelled glass-to-glass delay: each packet
// arriving as the server sends it). Several tolerances at once print one row each: the curve of
// bit rate against error.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "arguments.hpp"
#include "commands.hpp"
#include "face/data_paths.hpp"
#include "facs/expressions.hpp"
#include "facs/notation.hpp"
#include "stream/encoding.hpp"
#include "stream/ingest_source.hpp"
#include "stream/number_format.hpp"
#include "stream/source.hpp"

namespace facsimile::app {
namespace {

/// Bytes of headers on every packet: IPv4 (20) and TCP (20) without options. Linux adds the
/// 12-byte timestamp option by default (52 bytes); Ethernet framing adds 38 more on the wire.
constexpr double kDefaultOverheadBytes = 40.0;

struct EncodeArguments {
    std::string source;
    std::string mode = "keyframes";
    std::string tolerances = "0.1";
    double step = 0.02;
    double max_interval = 0.5;
    double rate_hz = 0.0;
    bool rate_given = false;
    double overhead = kDefaultOverheadBytes;
    std::string expressions;
    bool json = false;
    OpenFaceArguments openface;
};

std::vector<double> parseTolerances(const std::string& text) {
    std::vector<double> values;
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        std::size_t used = 0;
        double value = 0.0;
        try {
            value = std::stod(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != item.size() || !std::isfinite(value))
            throw CommandError("--tolerance '" + text + "': '" + item + "' is not a number");
        values.push_back(value);
    }
    if (values.empty()) throw CommandError("--tolerance is empty");
    return values;
}

/// The modes whose encoder has a tolerance (the others use it only to measure the delay).
bool usesTolerance(stream::StreamMode mode) {
    return mode == stream::StreamMode::Keyframes || mode == stream::StreamMode::Live;
}

nlohmann::ordered_json reportJson(const std::string& origin, const stream::EncodingReport& r,
                                  double overhead) {
    const double overhead_bytes = overhead * static_cast<double>(r.packets());
    const double upstream_total =
        static_cast<double>(r.upstream_bytes) + overhead * static_cast<double>(r.upstream_packets);
    nlohmann::ordered_json json;
    json["source"] = origin;
    json["mode"] = std::string(stream::streamModeName(r.settings.mode));
    if (r.settings.mode == stream::StreamMode::Keyframes ||
        r.settings.mode == stream::StreamMode::Live) {
        json["tolerance"] = r.settings.tolerance;
        json["max_interval_s"] = r.settings.max_interval;
    } else {
        json["latency_tolerance"] = r.settings.tolerance;
    }
    if (r.settings.mode != stream::StreamMode::Full)
        json["step"] = r.settings.step_hundredths / 100.0;
    json["frames"] = r.frames;
    json["au_channels"] = r.channels;
    json["duration_s"] = stream::roundToMilliseconds(r.duration_seconds);
    json["packets"] = r.packets();
    json["bytes"] = r.bytes();
    json["bits_per_second"] = stream::roundTo(r.bitsPerSecond(), 1);
    json["data_packets"] = r.data_packets;
    json["data_bytes"] = r.data_bytes;
    json["control_packets"] = r.control_packets;
    json["control_bytes"] = r.control_bytes;
    json["bytes_per_data_packet"] =
        r.data_packets ? stream::roundTo(static_cast<double>(r.data_bytes) / r.data_packets, 3)
                       : 0.0;
    json["mean_abs_error"] = stream::roundTo(r.fidelity.mean_abs_error, 5);
    json["max_abs_error"] = stream::roundTo(r.fidelity.max_abs_error, 5);
    json["p95_abs_error"] = stream::roundTo(r.fidelity.p95_abs_error, 5);
    json["error_samples"] = r.fidelity.samples;
    json["max_key_interval_s"] = stream::roundToMilliseconds(r.max_key_interval_seconds);
    json["latency_p50_s"] = stream::roundToMilliseconds(r.latency.p50_seconds);
    json["latency_p95_s"] = stream::roundToMilliseconds(r.latency.p95_seconds);
    json["latency_max_s"] = stream::roundToMilliseconds(r.latency.max_seconds);
    json["latency_frames"] = r.latency.frames;
    json["latency_unreached_frames"] = r.latency.unreached;
    json["latency_definition"] =
        "from a source frame's time to the first moment (1 ms steps) the played face is within "
        "the tolerance of that frame's values on every channel; each packet arrives as the "
        "server sends it (no network)";
    json["overhead"] = {
        {"bytes_per_packet", overhead},
        {"assumption",
         "IPv4 (20 bytes) + TCP (20 bytes) headers without options per packet; every packet is "
         "its own segment (TCP_NODELAY). Linux's default timestamp option makes it 52."},
        {"bytes", overhead_bytes},
        {"total_bytes", static_cast<double>(r.bytes()) + overhead_bytes},
        {"bits_per_second_with_overhead",
         stream::roundTo(r.bitsPerSecondWithOverhead(overhead), 1)},
    };
    json["upstream"] = {
        {"packets", r.upstream_packets},
        {"bytes", r.upstream_bytes},
        {"bits_per_second_with_overhead",
         r.duration_seconds > 0 ? std::round(80.0 * upstream_total / r.duration_seconds) / 10.0
                                : 0.0},
    };
    return json;
}

void printTable(const std::string& origin, const stream::AuTrack& track,
                const std::vector<stream::EncodingReport>& reports, double overhead) {
    std::printf("%s: %zu frames, %zu AU channels, %.2f s\n", origin.c_str(), track.frameCount(),
                track.channels.size(), track.durationSeconds());
    const stream::EncoderSettings& first = reports.front().settings;
    std::printf("mode %s", std::string(stream::streamModeName(first.mode)).c_str());
    if (first.mode != stream::StreamMode::Full)
        std::printf(", quantisation step %.2f", first.step_hundredths / 100.0);
    if (usesTolerance(first.mode)) std::printf(", max interval %g s", first.max_interval);
    std::printf("; errors are |played - source| in AU intensity (0..1) at every frame\n\n");
    std::printf("%9s %8s %8s %9s %13s %9s %9s %9s %10s %8s %8s %8s\n", "tolerance", "packets",
                "bytes", "bit/s", "bit/s+TCP/IP", "mean err", "p95 err", "max err", "max gap s",
                "delay50", "delay95", "delaymax");
    for (const stream::EncodingReport& r : reports) {
        char tolerance[16] = "-";
        if (usesTolerance(r.settings.mode))
            std::snprintf(tolerance, sizeof tolerance, "%g", r.settings.tolerance);
        std::printf("%9s %8zu %8zu %9.0f %13.0f %9.4f %9.4f %9.4f %10.2f %8.3f %8.3f %8.3f\n",
                    tolerance, r.packets(), r.bytes(), r.bitsPerSecond(),
                    r.bitsPerSecondWithOverhead(overhead), r.fidelity.mean_abs_error,
                    r.fidelity.p95_abs_error, r.fidelity.max_abs_error, r.max_key_interval_seconds,
                    r.latency.p50_seconds, r.latency.p95_seconds, r.latency.max_seconds);
    }
    std::printf(
        "\nbit/s: every byte the server sends ({=mode} and {-2} included) over the duration.\n"
        "bit/s+TCP/IP: plus %g bytes per packet (IPv4 + TCP headers without options, one segment "
        "per packet).\nupstream: the player's {1} per data packet (3 bytes, %g with headers)",
        overhead, 3 + overhead);
    if (first.mode != stream::StreamMode::Full) std::printf(" and its hello");
    std::printf(
        ".\ndelay50/95/max, s: from a source frame's time to the first moment the played face is "
        "within the tolerance (%g) of it on every channel, each packet arriving as it is sent",
        first.tolerance);
    if (reports.front().latency.unreached > 0)
        std::printf(" (%zu frames never reached)", reports.front().latency.unreached);
    std::printf(".\n");
}

void runEncode(const EncodeArguments& args) {
    const stream::StreamMode mode = parseStreamModeArgument(args.mode);
    if (!(args.overhead >= 0.0 && args.overhead <= 1000.0))
        throw CommandError("--overhead " + facs::formatNumber(static_cast<float>(args.overhead)) +
                           " is outside 0..1000 bytes per packet");
    const int step_hundredths = parseStepHundredths(args.step);
    std::vector<double> tolerances = parseTolerances(args.tolerances);
    // erase, not resize(1) (the list is never empty): GCC 12 at -O3 falsely reports -Warray-bounds.
    if (!usesTolerance(mode)) tolerances.erase(tolerances.begin() + 1, tolerances.end());

    const std::optional<facs::ExpressionSet> names = loadExpressionNames(args.expressions);
    stream::StreamSource source;
    stream::AuTrack track;
    try {
        stream::IngestOptions ingest;
        ingest.names = names ? &*names : nullptr;
        ingest.openface = args.openface.options();
        ingest.calibrated = [] { return std::optional<std::set<int>>(calibratedAus("")); };
        source = stream::loadRecording(args.source, ingest, [](const std::string& line) {
            std::fprintf(stderr, "%s\n", line.c_str());
        });
        track = stream::trackOf(
            source, stream::frameTimes(source, args.rate_given ? std::optional<double>(args.rate_hz)
                                                               : std::nullopt));
    } catch (const std::runtime_error& error) {  // SourceError, MappingError
        throw CommandError(error.what());
    }
    if (track.frameCount() < 2 || !(track.frameInterval() > 0.0))
        throw CommandError(source.origin + ": needs at least two frames at distinct times");

    std::vector<stream::EncodingReport> reports;
    for (double tolerance : tolerances) {
        stream::EncoderSettings settings;
        settings.mode = mode;
        settings.tolerance = tolerance;
        settings.step_hundredths = step_hundredths;
        settings.max_interval = args.max_interval;
        if (const std::vector<stream::ServerProblem> problems = stream::validate(settings);
            !problems.empty())
            throw CommandError(describeServerProblems(problems));
        reports.push_back(stream::encodeStream(source, track, settings));
    }
    if (args.json) {
        if (reports.size() == 1) {
            std::printf("%s\n",
                        reportJson(source.origin, reports.front(), args.overhead).dump(2).c_str());
        } else {
            nlohmann::ordered_json rows = nlohmann::ordered_json::array();
            for (const stream::EncodingReport& r : reports)
                rows.push_back(reportJson(source.origin, r, args.overhead));
            std::printf("%s\n", rows.dump(2).c_str());
        }
        return;
    }
    printTable(source.origin, track, reports, args.overhead);
}

}  // namespace

void addEncodeCommand(CLI::App& app) {
    auto args = std::make_shared<EncodeArguments>();
    auto* command = app.add_subcommand(
        "encode",
        "What an AU stream costs on the wire in the full, changes, keyframes or live mode, how "
        "faithfully the remote player reproduces it, and how far behind the source it plays");
    command
        ->add_option("SOURCE", args->source,
                     "OpenFace 2.x CSV, a tracker's recording (MediaPipe FILE.jsonl, a Live Link "
                     "recording: docs/ingest.md), or a script (one expression a line; needs "
                     "--rate)")
        ->required();
    command
        ->add_option("--mode", args->mode, "full (the paper's packets), changes, keyframes or live")
        ->capture_default_str();
    command
        ->add_option("--tolerance", args->tolerances,
                     "keyframes, live: largest miss allowed, in AU intensity 0..1 (a comma-"
                     "separated list prints one row each); every mode: the tolerance within which "
                     "the delay counts a frame as shown")
        ->capture_default_str();
    command
        ->add_option("--step", args->step,
                     "changes, keyframes: quantisation step of intensities, whole hundredths")
        ->capture_default_str();
    command
        ->add_option("--max-interval", args->max_interval,
                     "keyframes: seconds between key frames at most (bounds the player's delay); "
                     "live: seconds without a packet at most")
        ->capture_default_str();
    auto* rate = command->add_option("--rate", args->rate_hz,
                                     "frames per second (default: the CSV's timestamps; scripts "
                                     "need it)");
    command
        ->add_option("--overhead", args->overhead,
                     "header bytes per packet for the totals with overhead")
        ->capture_default_str();
    command->add_option("--expressions", args->expressions,
                        "named expressions for scripts (default: the shipped expressions.json)");
    command->add_flag("--json", args->json, "print the report as JSON");
    addOpenFaceOptions(*command, args->openface);
    command->callback([args, rate] {
        args->rate_given = rate->count() > 0;
        runEncode(*args);
    });
}

}  // namespace facsimile::app
