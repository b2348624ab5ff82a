// Each channel moves the landmarks FACS says it moves, in the right direction, visibly.

#include <doctest/doctest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>

#include "face/deform.hpp"
#include "face/face_fixture.hpp"

using facsimile::test::deformed;
using facsimile::test::rest;
using facsimile::test::shippedFace;

namespace {
constexpr float kVisible = 0.1f;  // cm: clearly visible at the default camera distance
}

TEST_CASE("zero activation gives the rest mesh exactly") {
    auto pose = deformed({});
    const auto& mesh = shippedFace().mesh;
    REQUIRE(pose.positions.size() == mesh.positions.size());
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) CHECK(pose.positions[v] == mesh.positions[v]);
}

TEST_CASE("zygomatic major lifts the lip corner up and outwards") {
    auto pose = deformed({{"Left_Zygomatic_Major", 1.0f}, {"Right_Zygomatic_Major", 1.0f}});
    for (const char* corner : {"lip_corner_left", "lip_corner_right"}) {
        CAPTURE(corner);
        glm::vec3 moved = pose.at(corner) - rest(corner);
        CHECK(moved.y > kVisible);
        CHECK(std::abs(pose.at(corner).x) > std::abs(rest(corner).x) + 0.05f);
    }
}

TEST_CASE("angular depressor lowers the lip corner") {
    auto pose = deformed({{"Left_Angular_Depressor", 1.0f}});
    CHECK(pose.at("lip_corner_left").y < rest("lip_corner_left").y - kVisible);
    CHECK(pose.at("lip_corner_right") == rest("lip_corner_right"));
}

TEST_CASE("frontalis inner raises the inner brow more than the outer") {
    auto pose = deformed({{"Left_Frontalis_Inner", 1.0f}});
    float inner = pose.at("inner_brow_left").y - rest("inner_brow_left").y;
    float outer = pose.at("outer_brow_left").y - rest("outer_brow_left").y;
    CHECK(inner > kVisible);
    CHECK(inner > outer + 0.05f);
}

TEST_CASE("frontalis outer raises the outer brow more than the inner") {
    auto pose = deformed({{"Right_Frontalis_Outer", 1.0f}});
    float inner = pose.at("inner_brow_right").y - rest("inner_brow_right").y;
    float outer = pose.at("outer_brow_right").y - rest("outer_brow_right").y;
    CHECK(outer > kVisible);
    CHECK(outer > inner + 0.05f);
}

TEST_CASE("corrugator draws the brows together and down") {
    auto pose = deformed({{"Left_Lateral_Corigator", 1.0f}, {"Right_Lateral_Corigator", 1.0f}});
    for (const char* brow : {"inner_brow_left", "inner_brow_right"}) {
        CAPTURE(brow);
        CHECK(std::abs(pose.at(brow).x) < std::abs(rest(brow).x) - 0.05f);
        CHECK(pose.at(brow).y < rest(brow).y - 0.05f);
    }
    float gap_rest = rest("inner_brow_left").x - rest("inner_brow_right").x;
    float gap_now = pose.at("inner_brow_left").x - pose.at("inner_brow_right").x;
    CHECK(gap_now < gap_rest - 2 * kVisible);
}

TEST_CASE("labii nasi raises the upper lip and leaves the lower lip") {
    auto pose = deformed({{"Left_Labi_Nasi", 1.0f}, {"Right_Labi_Nasi", 1.0f}});
    CHECK(pose.at("upper_lip").y > rest("upper_lip").y + kVisible);
    CHECK(pose.at("upper_inner_lip").y > rest("upper_inner_lip").y + kVisible);
    CHECK(std::abs(pose.at("lower_inner_lip").y - rest("lower_inner_lip").y) < 0.02f);
}

TEST_CASE("the mouth sphincter narrows the mouth") {
    auto pose = deformed({{"Orbicularis_Oris", 1.0f}});
    float rest_width = glm::distance(rest("lip_corner_left"), rest("lip_corner_right"));
    float width = glm::distance(pose.at("lip_corner_left"), pose.at("lip_corner_right"));
    CHECK(width < rest_width - 2 * kVisible);
    CHECK(pose.at("upper_lip").z > rest("upper_lip").z);  // pushed forwards
}

TEST_CASE("an eye sphincter at full activation closes the lid gap without crossing") {
    const auto& model = shippedFace();
    // Upper and lower lid vertices facing each other across each eye, inner to outer corner.
    const int left_upper[] = {466, 388, 387, 386, 385, 384, 398};
    const int left_lower[] = {249, 390, 373, 374, 380, 381, 382};
    const int right_upper[] = {246, 161, 160, 159, 158, 157, 173};
    const int right_lower[] = {7, 163, 144, 145, 153, 154, 155};
    for (const char* side : {"Left", "Right"}) {
        CAPTURE(side);
        bool left = std::string(side) == "Left";
        auto pose = deformed({{std::string(side) + "_Orbicularis_Oculi", 1.0f}});
        const auto& sphincter = model.rig.channel(*model.rig.channelIndex(std::string(side) + "_Orbicularis_Oculi")).sphincter;
        glm::vec3 minor = glm::normalize(glm::cross(sphincter.normal, sphincter.major_axis));
        if (minor.y < 0) minor = -minor;
        for (int k = 0; k < 7; ++k) {
            int up = left ? left_upper[k] : right_upper[k];
            int lo = left ? left_lower[k] : right_lower[k];
            float rest_gap = glm::dot(model.mesh.positions[up] - model.mesh.positions[lo], minor);
            float gap = glm::dot(pose.positions[up] - pose.positions[lo], minor);
            CAPTURE(k);
            CHECK(rest_gap > 0.1f);
            // Never crossed: both land on the slit, which curves up to the canthi, so facing
            // vertices a little apart along it may end a few micrometres apart in height.
            CHECK(gap >= -1e-3f);
            CHECK(gap < 0.03f);    // closed
        }
    }
}

// The lid channels whose slit runs through the canthi leave the canthi where they are, opening
// or closing, while the lid between them moves.
TEST_CASE("an eye sphincter on a slit through the canthi leaves the canthi still") {
    const auto& model = shippedFace();
    int curved = 0;
    for (const auto& channel : model.rig.channels()) {
        if (channel.kind != face::ChannelKind::Sphincter || !channel.sphincter.curved_slit)
            continue;
        ++curved;
        CAPTURE(channel.name);
        const std::string side = channel.name.starts_with("Left") ? "left" : "right";
        const auto pose = deformed({{channel.name, channel.max_value}});
        for (const std::string corner : {"eye_inner_corner_", "eye_outer_corner_"}) {
            CAPTURE(corner);
            CHECK(glm::distance(pose.at(corner + side), rest((corner + side).c_str())) < 1e-4f);
        }
        CHECK(glm::distance(pose.at("upper_eyelid_" + side),
                            rest(("upper_eyelid_" + side).c_str())) > kVisible);
    }
    CHECK(curved == 6);  // levator, palpebral orbicularis and lid droop, each side
}

TEST_CASE("a partial eye sphincter narrows the eye") {
    auto pose = deformed({{"Left_Orbicularis_Oculi", 0.5f}});
    float rest_gap = rest("upper_eyelid_left").y - rest("lower_eyelid_left").y;
    float gap = pose.at("upper_eyelid_left").y - pose.at("lower_eyelid_left").y;
    CHECK(gap < rest_gap * 0.7f);
    CHECK(gap > 0.05f);
}

TEST_CASE("levator palpebrae raises the upper lid") {
    auto pose = deformed({{"Right_Levator_Palpebrae", 1.0f}});
    CHECK(pose.at("upper_eyelid_right").y > rest("upper_eyelid_right").y + kVisible);
    CHECK(pose.at("lower_eyelid_right") == rest("lower_eyelid_right"));
}

TEST_CASE("the jaw lowers chin and lower lip while nose and upper lip stay") {
    auto pose = deformed({{"Jaw", 1.0f}});
    CHECK(pose.at("chin").y < rest("chin").y - 1.0f);
    CHECK(pose.at("lower_inner_lip").y < rest("lower_inner_lip").y - 0.8f);
    CHECK(pose.at("lower_lip").y < rest("lower_lip").y - 0.8f);
    CHECK(glm::distance(pose.at("nose_tip"), rest("nose_tip")) < 1e-5f);
    CHECK(glm::distance(pose.at("upper_lip"), rest("upper_lip")) < 1e-5f);
    CHECK(glm::distance(pose.at("upper_inner_lip"), rest("upper_inner_lip")) < 1e-5f);
    CHECK(glm::distance(pose.at("inner_brow_left"), rest("inner_brow_left")) < 1e-5f);
}

TEST_CASE("the lower teeth follow the jaw and the upper teeth stay") {
    const auto& mesh = shippedFace().mesh;
    auto pose = deformed({{"Jaw", 1.0f}});
    auto lower = *mesh.partIndex("teeth_lower");
    auto upper = *mesh.partIndex("teeth_upper");
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        if (mesh.vertex_part[v] == lower) CHECK(pose.positions[v].y < mesh.positions[v].y - 0.5f);
        if (mesh.vertex_part[v] == upper) CHECK(pose.positions[v] == mesh.positions[v]);
    }
}

TEST_CASE("sheet muscles: mentalis raises the chin, the lower lip depressor lowers the lower lip") {
    auto chin = deformed({{"Mentalis", 1.0f}});
    CHECK(chin.at("chin").y > rest("chin").y - 1e-5f);
    const auto& model = shippedFace();
    glm::vec3 boss = model.mesh.positions[200];  // the chin boss, below the lower lip
    CHECK(chin.positions[200].y > boss.y + kVisible);
    auto lip = deformed({{"Depressor_Labii_Inferioris", 1.0f}});
    CHECK(lip.at("lower_lip").y < rest("lower_lip").y - kVisible);
    CHECK(std::abs(lip.at("upper_inner_lip").y - rest("upper_inner_lip").y) < 0.02f);
}

TEST_CASE("risorius stretches the mouth sideways, levator anguli oris lifts the corner") {
    auto stretch = deformed({{"Left_Risorius", 1.0f}});
    CHECK(stretch.at("lip_corner_left").x > rest("lip_corner_left").x + kVisible);
    auto lift = deformed({{"Left_Levator_Anguli_Oris", 1.0f}});
    CHECK(lift.at("lip_corner_left").y > rest("lip_corner_left").y + kVisible);
}

TEST_CASE("left and right channels mirror each other") {
    const auto& model = shippedFace();
    const auto& mesh = model.mesh;
    // Mirror partner of every skin vertex, by rest position and texture coordinate (the closed
    // lips put an upper and a lower lip vertex at the same place).
    std::vector<int> partner(mesh.vertexCount(), -1);
    for (std::size_t a = 0; a < 468; ++a) {
        float best = 0.01f;
        for (std::size_t b = 0; b < 468; ++b) {
            glm::vec3 m = mesh.positions[b];
            m.x = -m.x;
            glm::vec2 uv = mesh.uvs[b];
            uv.x = 1.0f - uv.x;
            float uv_distance = glm::distance(mesh.uvs[a], uv);
            if (glm::distance(mesh.positions[a], m) < 1e-3f && uv_distance < best) {
                partner[a] = static_cast<int>(b);
                best = uv_distance;
            }
        }
    }
    for (std::size_t a = 0; a < 468; ++a) CHECK(partner[a] >= 0);
    for (const auto& channel : model.rig.channels()) {
        if (channel.name.rfind("Left_", 0) != 0) continue;
        std::string twin = "Right_" + channel.name.substr(5);
        CAPTURE(channel.name);
        REQUIRE(model.rig.channelIndex(twin));
        auto left = deformed({{channel.name, channel.max_value}});
        auto right = deformed({{twin, channel.max_value}});
        for (std::size_t v = 0; v < 468; ++v) {
            if (partner[v] < 0) continue;
            glm::vec3 dl = left.positions[v] - mesh.positions[v];
            glm::vec3 dr = right.positions[static_cast<std::size_t>(partner[v])] - mesh.positions[static_cast<std::size_t>(partner[v])];
            dr.x = -dr.x;
            CHECK(glm::distance(dl, dr) < 1e-3f);
        }
    }
}

TEST_CASE("a linear muscle's pull saturates: Waters' below half the way, then short of the tail") {
    CHECK(face::saturatedPull(0.0f) == 0.0f);
    CHECK(face::saturatedPull(0.3f) == 0.3f);
    CHECK(face::saturatedPull(face::kSaturationKnee) == face::kSaturationKnee);
    // Smooth at the knee: the slope just above it is still 1.
    const float step = 1e-3f;
    CHECK((face::saturatedPull(face::kSaturationKnee + step) - face::kSaturationKnee) / step ==
          doctest::Approx(1.0f).epsilon(0.01));
    // Rising, below the pull, and short of the tail (in float, until the gap rounds away).
    float previous = face::saturatedPull(face::kSaturationKnee);
    for (float pull = 0.55f; pull < 5.0f; pull += 0.05f) {
        CAPTURE(pull);
        const float fraction = face::saturatedPull(pull);
        CHECK(fraction > previous);
        CHECK(fraction < 1.0f);
        CHECK(fraction < pull);
        previous = fraction;
    }
    CHECK(face::saturatedPull(1e6f) <= 1.0f);
}

TEST_CASE("a strong linear muscle compresses the skin in front of its tail instead of folding it") {
    // Waters' formula moves a vertex d from the tail by strength * sin(pi d / (2 fall_start)) per
    // unit of activation: at activation 2 and strength 1.5, a vertex 1 cm out would move 2.1 cm,
    // past the tail and past every vertex between.
    face::Channel muscle;
    muscle.kind = face::ChannelKind::Linear;
    muscle.max_value = 2.0f;
    muscle.linear.tail = {0.0f, 0.0f, 0.0f};
    muscle.linear.head = {0.0f, 3.0f, 0.0f};
    muscle.linear.fall_start = 2.0f;
    muscle.linear.fall_end = 4.0f;
    muscle.linear.zone_degrees = 30.0f;
    muscle.linear.strength = 1.5f;
    float previous_end = 0.0f;
    for (float d = 0.1f; d < 4.0f; d += 0.1f) {
        CAPTURE(d);
        const glm::vec3 rest_point{0.0f, d, 0.0f};
        face::VertexInfluence influence;
        REQUIRE(face::evaluateInfluence(muscle, rest_point, 0.0f, influence));
        // A weak pull is Waters' own: amount * activation towards the tail.
        const float amount = std::abs(face::displacement(influence, 1e-3f).y) / 1e-3f;
        constexpr float pi = std::numbers::pi_v<float>;
        const float radial =
            d < 2.0f ? std::sin(pi * d / 4.0f) : std::cos((d - 2.0f) / 2.0f * pi / 2.0f);
        CHECK(amount == doctest::Approx(1.5f * radial).epsilon(0.01));
        // A strong one keeps every vertex on its side of the tail, in its order.
        const float end = rest_point.y + face::displacement(influence, 2.0f).y;
        CHECK(end > 0.0f);
        CHECK(end > previous_end);
        previous_end = end;
    }
}
