// Deformation per frame with every channel active: the precomputed-influence job against the
// straightforward every-vertex-every-muscle loop, on the shipped mesh.

#include <benchmark/benchmark.h>

#include "face/face_model.hpp"

namespace {

using namespace facsimile;

const face::FaceModel& shippedFace() {
    static const face::FaceModel model = face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    return model;
}

std::vector<float> everyChannelActive(const face::Rig& rig) {
    std::vector<float> values;
    for (const auto& c : rig.channels()) values.push_back(c.max_value * 0.5f);
    return values;
}

template <bool kReference>
void deformFrame(benchmark::State& state) {
    const auto& model = shippedFace();
    auto activations = everyChannelActive(model.rig);
    std::vector<glm::vec3> positions(model.mesh.vertexCount()), normals(model.mesh.vertexCount());
    face::DeformJob job{&model.mesh, &model.rig, &model.influence, activations, positions, normals};
    for (auto _ : state) {
        if constexpr (kReference) {
            job.runReference();
        } else {
            job.run();
        }
        benchmark::DoNotOptimize(positions.data());
    }
    state.counters["vertices"] = static_cast<double>(model.mesh.vertexCount());
    state.counters["channels"] = static_cast<double>(model.rig.channelCount());
}

void BM_DeformPrecomputed(benchmark::State& state) { deformFrame<false>(state); }
void BM_DeformEveryVertexEveryMuscle(benchmark::State& state) { deformFrame<true>(state); }

BENCHMARK(BM_DeformPrecomputed)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DeformEveryVertexEveryMuscle)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
