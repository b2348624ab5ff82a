// The stream on loopback: latency from the server's send to the key frame entering Playout
// (p50, p99), packets per second for several windows (to a Player, and to a raw client that only
// acknowledges), and fan-out to 10, 100 and 1000 raw clients receiving the real OpenFace clip at
// its own 25 fps: the server thread's CPU per client and whether every client keeps up (never
// more than a frame behind its timestamps), and glass to glass in every stream mode (the delay
// from a source frame to the played face showing it, bits and error). `--smoke` makes every run
// tiny for ctest. `facsimile bench --only latency,throughput,fanout,glass` measures the same.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "bench/measurements.hpp"
#include "bench_main.hpp"
#include "stream/source.hpp"

namespace {

using namespace facsimile;

const stream::PlayerResources& resources() {
    static const stream::PlayerResources shipped = bench::shippedPlayerResources();
    return shipped;
}

/// The real clip when the shared fixture is there; otherwise the fan-out runs are skipped.
const stream::StreamSource* realClip() {
    static const std::optional<stream::StreamSource> clip =
        []() -> std::optional<stream::StreamSource> {
        const std::filesystem::path path = std::filesystem::path(FACSIMILE_TEST_SHARED_DIR) /
                                           "fixtures" / "openface" / "facsvatar-demo-raw.csv";
        if (!std::filesystem::exists(path)) return std::nullopt;
        return stream::loadSource(path, nullptr);
    }();
    return clip ? &*clip : nullptr;
}

void latency(benchmark::State& state, std::size_t packets, double rate_hz, int window) {
    for (auto _ : state) {
        const bench::LatencyReport report = bench::measureLatency(
            bench::benchmarkPackets(realClip(), packets), rate_hz, window, resources());
        state.SetIterationTime(report.p50_us * 1e-6);
        state.counters["p50_us"] = report.p50_us;
        state.counters["p99_us"] = report.p99_us;
        state.counters["max_us"] = report.max_us;
        state.counters["samples"] = static_cast<double>(report.samples);
    }
}

void throughput(benchmark::State& state, std::size_t packets, int window, bool with_player) {
    for (auto _ : state) {
        const bench::ThroughputReport report = bench::measureThroughput(
            bench::benchmarkPackets(realClip(), packets), window, with_player, resources());
        state.SetIterationTime(1.0 / report.packets_per_second);
        state.counters["packets_per_s"] = report.packets_per_second;
        state.counters["packets"] = static_cast<double>(report.packets);
    }
}

void fanOut(benchmark::State& state, int clients, std::size_t frames) {
    const stream::StreamSource* clip = realClip();
    if (!clip) {
        state.SkipWithError("the OpenFace fixture is absent (../shared/fixtures/openface)");
        return;
    }
    for (auto _ : state) {
        const bench::FanOutReport report = bench::measureFanOut(*clip, clients, frames);
        state.SetIterationTime(report.wall_seconds);
        state.counters["kept_up"] = static_cast<double>(report.kept_up);
        state.counters["completed"] = static_cast<double>(report.completed);
        state.counters["server_core_pct"] = report.serverCorePercent();
        state.counters["per_client_pct"] = report.serverCorePercentPerClient();
        state.counters["clients_core_pct"] = report.clientCorePercent();
        state.counters["worst_lag_ms"] = report.worst_lag_ms;
        state.counters["p99_lag_ms"] = report.p99_lag_ms;
        if (report.completed != static_cast<std::size_t>(clients))
            state.SkipWithError("not every client received the whole clip");
    }
}

/// Glass to glass (issue #16): the clip at its own pace in one mode, `frames` of it (0: all).
void glass(benchmark::State& state, stream::StreamMode mode, std::size_t frames) {
    const stream::StreamSource* clip = realClip();
    if (!clip) {
        state.SkipWithError("the OpenFace fixture is absent (../shared/fixtures/openface)");
        return;
    }
    stream::StreamSource source = *clip;
    if (frames > 1 && frames < source.frames.size()) source.frames.resize(frames);
    bench::GlassOptions options;
    options.encoding.mode = mode;
    options.encoding.tolerance = 0.15;
    for (auto _ : state) {
        const bench::GlassReport report = bench::measureGlassToGlass(source, options);
        state.SetIterationTime(report.duration_seconds);
        state.counters["p50_ms"] = report.latency.p50_seconds * 1e3;
        state.counters["p95_ms"] = report.latency.p95_seconds * 1e3;
        state.counters["max_ms"] = report.latency.max_seconds * 1e3;
        state.counters["payload_bps"] = report.payloadBitsPerSecond();
        state.counters["wire_bps"] = report.wireBitsPerSecond().value_or(0.0);
        state.counters["mean_err"] = report.fidelity.mean_abs_error;
        if (report.latency.frames + report.latency.unreached != source.frames.size())
            state.SkipWithError("not every frame was measured");
    }
}

}  // namespace

void registerBenchmarks(bool smoke) {
    auto once = [](benchmark::internal::Benchmark* b) {
        b->Iterations(1)->UseManualTime()->Unit(benchmark::kMicrosecond);
    };
    once(benchmark::RegisterBenchmark("stream/latency/window:1", latency, smoke ? 40 : 1000,
                                      smoke ? 400.0 : 100.0, 1));
    for (int window : smoke ? std::vector<int>{1, 16} : std::vector<int>{1, 4, 16, 64}) {
        const std::size_t packets = smoke ? 200 : 20000;
        for (bool player : {true, false}) {
            const std::string name = std::string("stream/throughput/") +
                                     (player ? "player" : "raw_client") +
                                     "/window:" + std::to_string(window);
            once(benchmark::RegisterBenchmark(name.c_str(), throughput, packets, window, player));
        }
    }
    for (int clients : smoke ? std::vector<int>{10} : std::vector<int>{10, 100, 1000}) {
        const std::string name = "stream/fanout/clients:" + std::to_string(clients);
        once(benchmark::RegisterBenchmark(name.c_str(), fanOut, clients,
                                          std::size_t{smoke ? 10u : 0u}));
    }
    for (stream::StreamMode mode : {stream::StreamMode::Full, stream::StreamMode::Changes,
                                    stream::StreamMode::Keyframes, stream::StreamMode::Live}) {
        const std::string name = "stream/glass/" + std::string(stream::streamModeName(mode));
        once(
            benchmark::RegisterBenchmark(name.c_str(), glass, mode, std::size_t{smoke ? 25u : 0u}));
    }
}

void afterBenchmarks() {}

int main(int argc, char** argv) {
    return benchmarkMain(argc, argv);
}
