// Idle liveliness: blinks at natural rates, a small sway, and a source's own pose and blinks
// left alone.

#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "face/face_model.hpp"
#include "facs/idle_motion.hpp"
#include "facs/library.hpp"

using namespace facsimile;

namespace {

struct IdleFace {
    face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    facs::AuLibrary library = facs::AuLibrary::load(
        std::string(FACSIMILE_TEST_DATA_DIR) + "/au_library.json", facs::fromRig(model.rig));
};

const IdleFace& idleFace() {
    static const IdleFace face;
    return face;
}

std::size_t channelOf(const std::string& name) {
    const auto index = idleFace().model.rig.channelIndex(name);
    REQUIRE_MESSAGE(index, "no channel " << name);
    return *index;
}

}  // namespace

TEST_CASE("idle blinks: about 17 a minute, each shutting the eyes for about 0.3 s") {
    const facs::IdleMotion idle(idleFace().model.rig, idleFace().library);
    int blinks = 0;
    bool shut = false;
    double longest_shut = 0.0, shut_since = 0.0;
    const double step = 0.005;
    for (double t = 0.0; t < 600.0; t += step) {
        const bool now_shut = idle.blinkClosure(t) > 0.9;
        if (now_shut && !shut) {
            ++blinks;
            shut_since = t;
        }
        if (!now_shut && shut) longest_shut = std::max(longest_shut, t - shut_since);
        shut = now_shut;
    }
    const double per_minute = blinks / 10.0;
    CHECK(per_minute > 14.0);
    CHECK(per_minute < 20.0);
    CHECK(longest_shut < 0.15);  // near-shut only at the turn of a 0.3 s blink
    CHECK(idle.blinkClosure(-1.0) == 0.0);
}

TEST_CASE("idle sway stays within a few degrees and moves the head channels within range") {
    const auto& rig = idleFace().model.rig;
    const facs::IdleMotion idle(rig, idleFace().library);
    double largest = 0.0, smallest = 1e9;
    for (double t = 0.0; t < 300.0; t += 0.1) {
        const facs::IdleMotion::Sway s = idle.sway(t);
        largest = std::max({largest, std::abs(s.yaw), std::abs(s.pitch), std::abs(s.roll)});
        smallest = std::min(smallest, std::abs(s.yaw) + std::abs(s.pitch) + std::abs(s.roll));
        std::vector<float> activations(rig.channelCount(), 0.0f);
        idle.apply(t, activations);
        for (std::size_t c = 0; c < activations.size(); ++c) {
            CHECK(activations[c] >= rig.channel(c).min_value);
            CHECK(activations[c] <= rig.channel(c).max_value);
        }
    }
    CHECK(largest < 3.0);
    CHECK(largest > 1.0);
    std::vector<float> at_ten(rig.channelCount(), 0.0f);
    idle.apply(10.0, at_ten);
    CHECK(at_ten[channelOf("Head_Turn_Left")] + at_ten[channelOf("Head_Turn_Right")] > 0.0f);
}

TEST_CASE("a source with its own head pose or blink keeps it") {
    const auto& rig = idleFace().model.rig;
    const facs::IdleMotion idle(rig, idleFace().library);
    std::vector<float> posed(rig.channelCount(), 0.0f);
    posed[channelOf("Head_Down")] = 0.3f;
    idle.apply(10.0, posed);
    CHECK(posed[channelOf("Head_Down")] == 0.3f);
    CHECK(posed[channelOf("Head_Turn_Left")] == 0.0f);
    CHECK(posed[channelOf("Head_Turn_Right")] == 0.0f);
    CHECK(posed[channelOf("Head_Tilt_Left")] == 0.0f);
    // Find a moment mid-blink, then show that an open-eyed source face is closed by it and a
    // source's own blink is not touched.
    double mid_blink = -1.0;
    for (double t = 0.0; t < 10.0 && mid_blink < 0.0; t += 0.01)
        if (idle.blinkClosure(t) > 0.99) mid_blink = t;
    REQUIRE(mid_blink >= 0.0);
    std::vector<float> open(rig.channelCount(), 0.0f);
    idle.apply(mid_blink, open);
    CHECK(open[channelOf("Left_Orbicularis_Oculi")] > 0.95f);
    std::vector<float> own(rig.channelCount(), 0.0f);
    own[channelOf("Left_Orbicularis_Oculi")] = 0.6f;
    own[channelOf("Right_Orbicularis_Oculi")] = 0.6f;
    idle.apply(mid_blink, own);
    CHECK(own[channelOf("Left_Orbicularis_Oculi")] == 0.6f);
}
