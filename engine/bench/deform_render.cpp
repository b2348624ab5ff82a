#include <algorithm>
#include <chrono>

#include "bench/measurements.hpp"
#include "face/subdivide.hpp"
#include "render/offscreen_renderer.hpp"

namespace facsimile::bench {
namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values.empty() ? 0.0 : values[values.size() / 2];
}

double secondsSince(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

face::FaceModel subdividedFace(const face::FaceModel& model, int levels) {
    face::Mesh mesh = face::subdivide(model.mesh, levels);
    face::RigInfluence influence = face::RigInfluence::build(model.rig, mesh);
    return face::FaceModel{std::move(mesh), model.rig, std::move(influence), model.texture_path,
                           model.wrinkle_paths};
}

std::vector<float> everyChannelActive(const face::Rig& rig) {
    std::vector<float> values;
    for (const face::Channel& channel : rig.channels())
        values.push_back(channel.min_value + (channel.max_value - channel.min_value) * 0.5f);
    return values;
}

DeformTiming timeDeformation(const face::FaceModel& model, int levels, double seconds) {
    const std::vector<float> activations = everyChannelActive(model.rig);
    std::vector<glm::vec3> positions(model.mesh.vertexCount()), normals(model.mesh.vertexCount());
    const face::DeformJob job{&model.mesh, &model.rig, &model.influence,
                              activations, positions,  normals};
    // Microseconds per frame over a batch of `count` frames.
    auto batch = [&](bool reference, long count) {
        const Clock::time_point start = Clock::now();
        for (long i = 0; i < count; ++i) reference ? job.runReference() : job.run();
        return secondsSince(start) * 1e6 / static_cast<double>(count);
    };
    constexpr int kRounds = 7;
    const double budget_us = std::max(seconds, 0.01) * 1e6 / (2.0 * kRounds);
    const double run_once = std::max(batch(false, 1), 0.01);
    const double reference_once = std::max(batch(true, 1), 0.01);
    const long run_count = std::max(1L, static_cast<long>(budget_us / run_once));
    const long reference_count = std::max(1L, static_cast<long>(budget_us / reference_once));
    std::vector<double> run_times, reference_times;
    for (int round = 0; round < kRounds; ++round) {
        run_times.push_back(batch(false, run_count));
        reference_times.push_back(batch(true, reference_count));
    }
    DeformTiming timing;
    timing.levels = levels;
    timing.vertices = model.mesh.vertexCount();
    timing.triangles = model.mesh.triangles.size();
    timing.influences = model.influence.totalInfluences();
    timing.precomputed_us = median(run_times);
    timing.reference_us = median(reference_times);
    return timing;
}

RenderTiming timeFaceRendering(const face::FaceModel& model, int width, int height, int frames,
                               const render::RenderOptions& options) {
    render::OffscreenRenderer renderer(model);
    const std::vector<float> activations = everyChannelActive(model.rig);
    const render::OrbitCamera camera = render::OrbitCamera::preset(render::ViewPreset::Front);
    frames = std::max(frames, 1);
    RenderTiming timing;
    timing.width = width;
    timing.height = height;
    timing.frames = frames;
    timing.renderer = renderer.rendererName();
    for (int i = 0; i < 3; ++i) (void)renderer.render(activations, camera, options, width, height);
    Clock::time_point start = Clock::now();
    for (int i = 0; i < frames; ++i)
        (void)renderer.render(activations, camera, options, width, height);
    timing.fps_with_readback = frames / secondsSince(start);
    for (int i = 0; i < 3; ++i) renderer.draw(activations, camera, options, width, height);
    start = Clock::now();
    for (int i = 0; i < frames; ++i) renderer.draw(activations, camera, options, width, height);
    timing.fps_draw_only = frames / secondsSince(start);
    return timing;
}

}  // namespace facsimile::bench
