// Frames per second at 1024x768 with Mesa's software OpenGL (or whatever EGL gives): the face
// alone through OffscreenRenderer (deform every channel, draw with 4x MSAA, resolve; with and
// without reading the pixels back), and the whole suite as a process (`facsimile
// --quit-after-frames N` twice, the difference cancelling start-up; needs a display, e.g. the
// xvfb-run that `make test` wraps ctest in). `facsimile bench --only render,suite` measures the
// same.

#include <cstdio>
#include <memory>
#include <string>

#include "bench/measurements.hpp"
#include "bench_main.hpp"
#include "render/offscreen_renderer.hpp"

namespace {

using namespace facsimile;

constexpr int kWidth = 1024;
constexpr int kHeight = 768;

const face::FaceModel& shippedFace() {
    static const face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    return model;
}

render::OffscreenRenderer& renderer() {
    static render::OffscreenRenderer instance(shippedFace());
    return instance;
}

void renderFace(benchmark::State& state, bool readback) {
    const std::vector<float> activations = bench::everyChannelActive(shippedFace().rig);
    const render::OrbitCamera camera = render::OrbitCamera::preset(render::ViewPreset::Front);
    const render::RenderOptions options;
    // The first frames compile shaders and allocate the targets.
    for (int i = 0; i < 3; ++i) renderer().draw(activations, camera, options, kWidth, kHeight);
    for (auto _ : state) {
        if (readback) {
            render::Image image = renderer().render(activations, camera, options, kWidth, kHeight);
            benchmark::DoNotOptimize(image.rgba.data());
        } else {
            renderer().draw(activations, camera, options, kWidth, kHeight);
        }
    }
    state.counters["fps"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
    state.SetLabel(renderer().rendererName());
}

void renderSuite(benchmark::State& state, int frames_short, int frames_long) {
    for (auto _ : state) {
        const bench::SuiteTiming timing =
            bench::timeSuite(FACSIMILE_EXE, kWidth, kHeight, frames_short, frames_long);
        if (!timing.measured) {
            state.SkipWithError(timing.skipped.c_str());
            return;
        }
        state.SetIterationTime(1.0 / timing.fps);
        state.counters["fps"] = timing.fps;
        state.counters["startup_s"] = timing.startup_seconds;
        state.counters["frames"] = timing.frames;
    }
}

}  // namespace

void registerBenchmarks(bool smoke) {
    const std::string size = std::to_string(kWidth) + "x" + std::to_string(kHeight);
    // Mesa renders on worker threads: frames per second is by the wall clock, not this thread's
    // CPU.
    benchmark::RegisterBenchmark(("render/face/" + size + "/with_readback").c_str(), renderFace,
                                 true)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("render/face/" + size + "/draw_only").c_str(), renderFace, false)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("render/suite/" + size).c_str(), renderSuite, smoke ? 2 : 30,
                                 smoke ? 8 : 330)
        ->Iterations(1)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
}

void afterBenchmarks() {}

int main(int argc, char** argv) {
    return benchmarkMain(argc, argv);
}
