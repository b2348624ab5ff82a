// Deformation per frame with every channel active (each at half its range): the
// precomputed-influence job (DeformJob::run) against the straightforward every-vertex-every-muscle
// loop (DeformJob::runReference), on the shipped mesh and on the mesh subdivided once (4x the
// triangles) and twice (16x), the rig's influence precomputed again on each. After the runs the
// program prints reference / precomputed per mesh. `facsimile bench --only deform` measures the
// same with its own timer. Also: the ambient occlusion the renderer works out once, on its first
// draw with `ambient_occlusion` on, for the shipped head's vertices.

#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "bench/measurements.hpp"
#include "bench_main.hpp"
#include "face/face_model.hpp"
#include "face/occlusion.hpp"

namespace {

using namespace facsimile;

const char* const kMeshNames[] = {"shipped", "4x", "16x"};

const face::FaceModel& faceAt(int levels) {
    static const face::FaceModel shipped =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    static std::map<int, std::unique_ptr<face::FaceModel>> subdivided;
    if (levels == 0) return shipped;
    auto& slot = subdivided[levels];
    if (!slot) slot = std::make_unique<face::FaceModel>(bench::subdividedFace(shipped, levels));
    return *slot;
}

void deformFrame(benchmark::State& state, int levels, bool reference) {
    const face::FaceModel& model = faceAt(levels);
    const std::vector<float> activations = bench::everyChannelActive(model.rig);
    std::vector<glm::vec3> positions(model.mesh.vertexCount()), normals(model.mesh.vertexCount());
    const face::DeformJob job{&model.mesh, &model.rig, &model.influence,
                              activations, positions,  normals};
    for (auto _ : state) {
        reference ? job.runReference() : job.run();
        benchmark::DoNotOptimize(positions.data());
        benchmark::ClobberMemory();
    }
    state.counters["vertices"] = static_cast<double>(model.mesh.vertexCount());
    state.counters["triangles"] = static_cast<double>(model.mesh.triangles.size());
    state.counters["channels"] = static_cast<double>(model.rig.channelCount());
}

void ambientOcclusion(benchmark::State& state) {
    const face::Mesh& mesh = faceAt(0).mesh;
    std::vector<glm::vec3> normals(mesh.vertexCount());
    face::computeNormals(mesh.positions, mesh.triangles, normals);
    std::vector<std::uint32_t> every_vertex(mesh.vertexCount());
    for (std::uint32_t v = 0; v < every_vertex.size(); ++v) every_vertex[v] = v;
    for (auto _ : state) {
        std::vector<float> open =
            face::ambientOcclusion(mesh.positions, normals, mesh.triangles, every_vertex);
        benchmark::DoNotOptimize(open.data());
    }
    state.counters["vertices"] = static_cast<double>(mesh.vertexCount());
    state.counters["rays"] = static_cast<double>(face::OcclusionSettings{}.rays);
}

/// Keeps each run's time per iteration so that the ratios can be printed at the end.
class RatioReporter : public benchmark::ConsoleReporter {
  public:
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& run : runs)
            if (run.run_type == Run::RT_Iteration)
                times[run.benchmark_name()] = run.GetAdjustedRealTime();
    }
    std::map<std::string, double> times;
};

RatioReporter g_reporter;

}  // namespace

void registerBenchmarks(bool) {
    for (int levels = 0; levels <= 2; ++levels) {
        for (bool reference : {false, true}) {
            const std::string name = std::string("deform/") + kMeshNames[levels] +
                                     (reference ? "/every_vertex_every_channel" : "/precomputed");
            benchmark::RegisterBenchmark(name.c_str(), deformFrame, levels, reference)
                ->Unit(benchmark::kMicrosecond);
        }
    }
    benchmark::RegisterBenchmark("ambient_occlusion/shipped", ambientOcclusion)
        ->Unit(benchmark::kMillisecond);
}

void afterBenchmarks() {
    std::printf("\nreference / precomputed, same run:\n");
    for (int levels = 0; levels <= 2; ++levels) {
        const std::string stem = std::string("deform/") + kMeshNames[levels];
        const auto fast = g_reporter.times.find(stem + "/precomputed");
        const auto slow = g_reporter.times.find(stem + "/every_vertex_every_channel");
        if (fast == g_reporter.times.end() || slow == g_reporter.times.end() || fast->second <= 0)
            continue;
        std::printf("  %-8s %6.1fx  (%zu vertices)\n", kMeshNames[levels],
                    slow->second / fast->second, faceAt(levels).mesh.vertexCount());
    }
}

int main(int argc, char** argv) {
    return benchmarkMain(argc, argv, &g_reporter);
}
