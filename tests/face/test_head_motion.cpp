// Head and eye positions on the rig (AU 51-58, 61-64): which way each turns, the neck taking part
// of a turn, the collar still, the lids never crossing, and the rig file's checks.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <string>

#include "face/deform.hpp"
#include "face/face_model.hpp"
#include "face/head_motion.hpp"
#include "face_fixture.hpp"

using namespace facsimile;

namespace {

float lowestY() {
    float lowest = 1e9f;
    for (const auto& p : test::shippedFace().mesh.positions) lowest = std::min(lowest, p.y);
    return lowest;
}

std::string headRigWith(const std::string& channel, const std::string& extra = "") {
    return R"({"format": "facsimile.rig", "version": 1, "channels": [)" + channel + "]" + extra +
           "}";
}

}  // namespace

TEST_CASE("head turns go the subject's way, about the neck, and the collar stays still") {
    const float collar = lowestY();
    struct Turn {
        const char* channel;
        const char* landmark;
        glm::vec3 direction;  // +x the subject's left, +y up, +z forward
    };
    for (const Turn& turn :
         {Turn{"Head_Turn_Left", "nose_tip", {1, 0, 0}},
          Turn{"Head_Turn_Right", "nose_tip", {-1, 0, 0}}, Turn{"Head_Up", "nose_tip", {0, 1, 0}},
          Turn{"Head_Down", "nose_tip", {0, -1, 0}},
          Turn{"Head_Tilt_Left", "forehead_top", {1, 0, 0}},
          Turn{"Head_Tilt_Right", "forehead_top", {-1, 0, 0}},
          Turn{"Head_Forward", "nose_tip", {0, 0, 1}}, Turn{"Head_Back", "nose_tip", {0, 0, -1}}}) {
        CAPTURE(turn.channel);
        const test::Pose pose = test::deformed({{turn.channel, 1.0f}});
        CHECK(glm::dot(pose.at(turn.landmark) - test::rest(turn.landmark), turn.direction) > 2.5f);
        std::size_t still = 0;
        const auto& mesh = test::shippedFace().mesh;
        for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
            if (mesh.positions[v].y > collar + 0.25f) continue;
            CHECK(glm::distance(pose.positions[v], mesh.positions[v]) < 1e-5f);
            ++still;
        }
        CHECK(still > 10);
    }
}

TEST_CASE("a turn is rigid on the face and shared by the neck, which bends part of the way") {
    const auto& model = test::shippedFace();
    const test::Pose pose = test::deformed({{"Head_Turn_Left", 0.5f}});  // 20 degrees
    // The face turns as a body: the distance between two landmarks is kept.
    CHECK(glm::distance(pose.at("eye_outer_corner_left"), pose.at("chin")) ==
          doctest::Approx(glm::distance(test::rest("eye_outer_corner_left"), test::rest("chin")))
              .epsilon(1e-4));
    // The eyes' line turns by the whole 20 degrees...
    const glm::vec3 across = pose.at("eye_outer_corner_left") - pose.at("eye_outer_corner_right");
    const float face_degrees = std::atan2(-across.z, across.x) * 180.0f / 3.14159265f;
    CHECK(face_degrees == doctest::Approx(20.0f).epsilon(0.01));
    // ... and a vertex half-way down the front of the neck by part of it.
    const float collar = lowestY();
    const float chin_y = test::rest("chin").y;
    bool found = false;
    for (std::size_t v = 0; v < model.mesh.vertexCount(); ++v) {
        const glm::vec3& rest = model.mesh.positions[v];
        if (std::abs(rest.y - 0.5f * (collar + chin_y)) > 0.4f || rest.z < -4.0f ||
            std::abs(rest.x) > 1.5f)
            continue;
        const glm::vec3 moved = pose.positions[v] - rest;
        CAPTURE(moved.x);
        CHECK(moved.x > 0.05f);
        CHECK(moved.x < (pose.at("chin") - test::rest("chin")).x);
        found = true;
    }
    CHECK(found);
}

TEST_CASE("closed lids looking down stay closed: the lower lid follows like the upper") {
    const std::vector<std::pair<std::string, float>> blink = {{"Left_Orbicularis_Oculi", 1.0f},
                                                              {"Right_Orbicularis_Oculi", 1.0f}};
    auto with_look_down = blink;
    with_look_down.emplace_back("Eyes_Down", 1.0f);
    const test::Pose closed = test::deformed(blink);
    const test::Pose closed_down = test::deformed(with_look_down);
    for (const char* side : {"left", "right"}) {
        CAPTURE(side);
        const std::string upper = std::string("upper_eyelid_") + side;
        const std::string lower = std::string("lower_eyelid_") + side;
        const float gap = closed.at(upper).y - closed.at(lower).y;
        const float gap_down = closed_down.at(upper).y - closed_down.at(lower).y;
        CAPTURE(gap);
        CHECK(gap_down > gap - 0.02f);  // the lids move down together, as shut as before
        CHECK(closed_down.at(upper).y < closed.at(upper).y - 0.2f);
    }
}

TEST_CASE("how shut the lids are reads 0 open, near 1 shut, by eye, and a turned head keeps it") {
    const auto& eyes = test::shippedFace().influence.headMotion().eyes;
    REQUIRE(eyes.size() == 2);
    const auto closure = [&](const test::Pose& pose) {
        return std::pair(face::lidClosure(eyes[0], pose.positions),
                         face::lidClosure(eyes[1], pose.positions));
    };
    const auto [open_a, open_b] = closure(test::deformed({}));
    CHECK(open_a == doctest::Approx(0.0f));
    CHECK(open_b == doctest::Approx(0.0f));
    // Wide open (the upper lid raised) counts as open, not as less than open.
    const auto [wide_a, wide_b] = closure(
        test::deformed({{"Left_Levator_Palpebrae", 1.0f}, {"Right_Levator_Palpebrae", 1.0f}}));
    CHECK(wide_a == 0.0f);
    CHECK(wide_b == 0.0f);
    // One eye shut: it reads shut (its margins under a fifth of their rest gap apart), the other
    // open; turned and tilted, the head gives the same readings.
    const std::vector<std::pair<std::string, float>> wink = {{"Left_Orbicularis_Oculi", 1.0f}};
    auto turned = wink;
    turned.emplace_back("Head_Turn_Right", 1.0f);
    turned.emplace_back("Head_Tilt_Left", 1.0f);
    const auto [shut_a, shut_b] = closure(test::deformed(wink));
    const auto [turned_a, turned_b] = closure(test::deformed(turned));
    CHECK(std::max(shut_a, shut_b) > 0.8f);
    CHECK(std::min(shut_a, shut_b) < 0.05f);
    CHECK(turned_a == doctest::Approx(shut_a).epsilon(0.01));
    CHECK(turned_b == doctest::Approx(shut_b).epsilon(0.01));
}

TEST_CASE("the head's pose sums its channels per axis, in degrees and cm") {
    const auto& rig = test::shippedFace().rig;
    const face::HeadPose pose =
        face::headPoseOf(rig, face::activationsByName(rig, {{"Head_Turn_Left", 0.5f},
                                                            {"Head_Turn_Right", 0.25f},
                                                            {"Head_Down", 1.0f},
                                                            {"Head_Forward", 0.5f},
                                                            {"Eyes_Up", 0.5f}}));
    CHECK(pose.yaw_degrees == doctest::Approx(10.0f));
    CHECK(pose.pitch_degrees == doctest::Approx(-40.0f));
    CHECK(pose.roll_degrees == 0.0f);
    CHECK(pose.forward_cm == doctest::Approx(1.5f * rig.placementScale()));
    CHECK(pose.eye_pitch_degrees == doctest::Approx(15.0f));
    CHECK(pose.eye_yaw_degrees == 0.0f);
    CHECK_THROWS_AS(face::headPoseOf(rig, std::vector<float>(3, 0.0f)), std::invalid_argument);
}

TEST_CASE("run and the reference loop agree with the head and eyes moved") {
    const auto& model = test::shippedFace();
    const std::vector<float> activations =
        face::activationsByName(model.rig, {{"Head_Turn_Left", 0.7f},
                                            {"Head_Up", 0.3f},
                                            {"Head_Tilt_Right", 0.4f},
                                            {"Head_Back", 0.2f},
                                            {"Eyes_Right", 0.6f},
                                            {"Eyes_Down", 0.5f},
                                            {"Jaw", 0.5f}});
    std::vector<glm::vec3> fast(model.mesh.vertexCount()), slow(model.mesh.vertexCount());
    face::DeformJob job{&model.mesh, &model.rig, &model.influence, activations, fast, {}};
    job.run();
    job.positions = slow;
    job.runReference();
    float worst = 0.0f;
    for (std::size_t v = 0; v < fast.size(); ++v)
        worst = std::max(worst, glm::distance(fast[v], slow[v]));
    CHECK(worst < 1e-5f);
}

TEST_CASE("head and eye channels and their rig sections are checked field by field") {
    const std::string base = R"({"name": "Turn", "kind": "head", "range": [0, 1], )";
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(headRigWith(base + R"("motion": "spin", "amount": 40})"), "r"),
        doctest::Contains("channels.Turn.motion: 'spin' is not one of yaw, pitch, "
                          "roll, forward"),
        face::RigError);
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(
            headRigWith(
                R"({"name": "Look", "kind": "eyes", "range": [0, 1], "motion": "roll", "amount": 10})"),
            "r"),
        doctest::Contains("channels.Look.motion: 'roll' is not one of yaw, pitch"), face::RigError);
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(headRigWith(base + R"("motion": "yaw", "amount": 0})"), "r"),
        doctest::Contains("channels.Turn.amount: must be non-zero degrees"), face::RigError);
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(
            headRigWith(
                R"({"name": "Turn", "kind": "head", "range": [-1, 1], "motion": "yaw", "amount": 40})"),
            "r"),
        doctest::Contains("channels.Turn.range: must not go below 0"), face::RigError);
    const std::string turn = base + R"("motion": "yaw", "amount": 40})";
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(
            headRigWith(
                turn,
                R"(, "head_motion": {"head_pivot": [0, 0, 0], "neck_pivot": [0, -9, 0], "head_blend_axis": [0, 1, 0], "neck_share": 1.0, "head_blend": [-1, 1], "neck_blend": [0, 4]})"),
            "r"),
        doctest::Contains("head_motion.neck_share: must be within 0..1"), face::RigError);
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(
            headRigWith(
                turn,
                R"(, "head_motion": {"head_pivot": [0, 0, 0], "neck_pivot": [0, -9, 0], "head_blend_axis": [0, 1, 0], "neck_share": 0.3, "head_blend": [1, -1], "neck_blend": [0, 4]})"),
            "r"),
        doctest::Contains("head_motion.head_blend: end must be greater than start"),
        face::RigError);
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(
            headRigWith(
                turn,
                R"(, "eye_motion": {"eyes": [{"part": "eye_left", "inner_corner": "a", "outer_corner": "b", "upper_lid": "c", "lower_lid": "d"}], "upper_lid_follow": 0.3, "lower_lid_follow": 0.5, "lid_reach_above": 1, "lid_reach_below": 1})"),
            "r"),
        doctest::Contains("eye_motion.lower_lid_follow: must not exceed upper_lid_follow"),
        face::RigError);
    const std::string eyes =
        R"("eyes": [{"part": "eye_left", "inner_corner": "a", "outer_corner": "b", "upper_lid": "c", "lower_lid": "d"}])";
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(headRigWith(turn, R"(, "eye_motion": {)" + eyes + R"(, "lid_parts": []})"),
                         "r"),
        doctest::Contains("eye_motion.lid_parts: must be a non-empty array of part names"),
        face::RigError);
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(
            headRigWith(turn, R"(, "eye_motion": {)" + eyes + R"(, "lid_parts": ["skin", 3]})"),
            "r"),
        doctest::Contains("eye_motion.lid_parts: must be a non-empty array of part names"),
        face::RigError);
    // One part by the older name, several by the list.
    CHECK(face::Rig::parse(
              headRigWith(
                  turn, R"(, "eye_motion": {)" + eyes +
                            R"(, "lid_part": "lids", "lid_reach_above": 1, "lid_reach_below": 1})"),
              "r")
              .eyeMotion()
              .lid_parts == std::vector<std::string>{"lids"});
    CHECK(
        face::Rig::parse(
            headRigWith(
                turn,
                R"(, "eye_motion": {)" + eyes +
                    R"(, "lid_parts": ["skin", "lining"], "lid_reach_above": 1, "lid_reach_below": 1})"),
            "r")
            .eyeMotion()
            .lid_parts == std::vector<std::string>{"skin", "lining"});
}

TEST_CASE("the sockets' linings slide with the lids they hang from") {
    // Each lining's rim is its lid margin; the ring just behind it must go where the margin goes,
    // whether a muscle moves the lid (AU 5) or the lid follows the eye (AU 63, 64), or the lining
    // would be drawn across the eye.
    const auto& mesh = test::shippedFace().mesh;
    for (const char* name : {"eye_socket_left", "eye_socket_right"}) {
        CAPTURE(name);
        const auto part = mesh.partIndex(name);
        REQUIRE(part);
        // The lining's vertices that share a triangle with a margin vertex, paired with it.
        std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
        for (const glm::uvec3& t : mesh.triangles) {
            for (auto [a, b] : {std::pair{t.x, t.y}, {t.y, t.z}, {t.z, t.x}}) {
                if (mesh.vertex_part[a] == *part &&
                    mesh.parts[mesh.vertex_part[b]].name == "skin" &&
                    glm::distance(mesh.positions[a], mesh.positions[b]) < 0.06f)
                    pairs.emplace_back(a, b);
            }
        }
        REQUIRE(pairs.size() >= 16);
        const std::vector<std::pair<std::string, float>> poses[] = {
            {{"Left_Levator_Palpebrae", 1.0f}, {"Right_Levator_Palpebrae", 1.0f}},
            {{"Eyes_Up", 1.0f}},
            {{"Eyes_Down", 1.0f}}};
        for (const auto& channels : poses) {
            CAPTURE(channels.front().first);
            const test::Pose pose = test::deformed(channels);
            float worst = 0.0f, moved = 0.0f;
            for (auto [lining, margin] : pairs) {
                const glm::vec3 margin_moved = pose.positions[margin] - mesh.positions[margin];
                const glm::vec3 lining_moved = pose.positions[lining] - mesh.positions[lining];
                worst = std::max(worst, glm::distance(margin_moved, lining_moved));
                moved = std::max(moved, glm::length(margin_moved));
            }
            INFO("the margin moves up to " << moved * 10 << " mm; the ring behind it strays "
                                           << worst * 10 << " mm from it");
            CHECK(moved > 0.2f);
            CHECK(worst < 0.05f);
        }
    }
}
