// The shipped AU library, on the shipped face: each calibrated AU moves the landmarks the way
// its FACS description says (measured on the deformed mesh, not on the recorded numbers).

#include <cmath>
#include <string>

#include <doctest/doctest.h>

#include "face/face_model.hpp"
#include "facs/evaluate.hpp"
#include "facs/library.hpp"

using namespace facsimile;

namespace {

struct Face {
    face::FaceModel model = face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    facs::AuLibrary library =
        facs::AuLibrary::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/au_library.json", facs::fromRig(model.rig));
};

const Face& shipped() {
    static const Face face;
    return face;
}

// Landmark positions for one AU at full intensity (no rules), and at rest.
struct Shape {
    std::vector<glm::vec3> positions;
    glm::vec3 at(const char* landmark) const {
        return positions[static_cast<std::size_t>(shipped().model.rig.landmark(landmark))];
    }
};

Shape restShape() { return Shape{shipped().model.mesh.positions}; }

Shape shapeOf(int au) {
    const auto& face = shipped();
    REQUIRE_MESSAGE(face.library.find(au), "AU " << au << " is not calibrated in data/au_library.json");
    facs::Expression expression{{{au, 1.0f, facs::Side::Both}}};
    facs::Evaluation result = facs::evaluate(expression, face.library, nullptr, facs::MixerKind::Average);
    std::vector<float> activations = facs::toRigOrder(result.muscles, face.model.rig);
    Shape shape;
    std::vector<glm::vec3> normals;
    face.model.deform(activations, shape.positions, normals);
    return shape;
}

float eyeOpening(const Shape& s) {
    return (s.at("upper_eyelid_left").y - s.at("lower_eyelid_left").y) +
           (s.at("upper_eyelid_right").y - s.at("lower_eyelid_right").y);
}

float browRise(const Shape& s, const Shape& rest, const char* landmark) {
    return s.at(landmark).y - rest.at(landmark).y;
}

constexpr float kVisible = 0.1f;  // cm

}  // namespace

TEST_CASE("the shipped library calibrates Table 1's AUs plus 11, 25, 27, 43 and 45") {
    for (int au : {1, 2, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16, 17, 20, 23, 25, 26, 27, 43, 45}) {
        CAPTURE(au);
        CHECK(shipped().library.find(au));
    }
}

TEST_CASE("AU1 raises the inner brow more than the outer; AU2 the reverse") {
    Shape rest = restShape(), au1 = shapeOf(1), au2 = shapeOf(2);
    for (const char* side : {"left", "right"}) {
        CAPTURE(side);
        std::string inner = std::string("inner_brow_") + side, outer = std::string("outer_brow_") + side;
        CHECK(browRise(au1, rest, inner.c_str()) > kVisible);
        CHECK(browRise(au1, rest, inner.c_str()) > browRise(au1, rest, outer.c_str()) + 0.05f);
        CHECK(browRise(au2, rest, outer.c_str()) > kVisible);
        CHECK(browRise(au2, rest, outer.c_str()) > browRise(au2, rest, inner.c_str()) + 0.05f);
    }
}

TEST_CASE("AU4 lowers and draws the brows together") {
    Shape rest = restShape(), au4 = shapeOf(4);
    CHECK(browRise(au4, rest, "inner_brow_left") < -0.05f);
    CHECK(browRise(au4, rest, "inner_brow_right") < -0.05f);
    float gap_rest = rest.at("inner_brow_left").x - rest.at("inner_brow_right").x;
    float gap = au4.at("inner_brow_left").x - au4.at("inner_brow_right").x;
    CHECK(gap < gap_rest - 2 * kVisible);
}

TEST_CASE("AU5 widens the eye opening; AU6 and AU7 narrow it; AU43 and AU45 close it") {
    float rest = eyeOpening(restShape());
    CHECK(eyeOpening(shapeOf(5)) > rest + 2 * kVisible);
    CHECK(eyeOpening(shapeOf(6)) < rest * 0.85f);
    CHECK(eyeOpening(shapeOf(7)) < rest * 0.75f);
    CHECK(eyeOpening(shapeOf(7)) < eyeOpening(shapeOf(6)));
    CHECK(eyeOpening(shapeOf(43)) < 0.05f);
    CHECK(eyeOpening(shapeOf(45)) < 0.05f);
    CHECK(eyeOpening(shapeOf(43)) >= -1e-3f);  // measured in y; the slit is tilted slightly
}

TEST_CASE("AU9 and AU10 raise the upper lip") {
    Shape rest = restShape();
    for (int au : {9, 10}) {
        CAPTURE(au);
        CHECK(shapeOf(au).at("upper_lip").y > rest.at("upper_lip").y + kVisible);
    }
    // AU9 wrinkles the nose: the nose wings rise.
    CHECK(shapeOf(9).at("nose_wing_left").y > rest.at("nose_wing_left").y + kVisible);
}

TEST_CASE("AU12 lifts the lip corners outwards; AU15 lowers them") {
    Shape rest = restShape(), au12 = shapeOf(12), au15 = shapeOf(15);
    for (const char* corner : {"lip_corner_left", "lip_corner_right"}) {
        CAPTURE(corner);
        CHECK(au12.at(corner).y > rest.at(corner).y + kVisible);
        CHECK(std::abs(au12.at(corner).x) > std::abs(rest.at(corner).x) + 0.05f);
        CHECK(au15.at(corner).y < rest.at(corner).y - kVisible);
    }
}

TEST_CASE("AU17 raises the lower lip; AU16 lowers it") {
    Shape rest = restShape();
    CHECK(shapeOf(17).at("lower_lip").y > rest.at("lower_lip").y + kVisible);
    CHECK(shapeOf(16).at("lower_lip").y < rest.at("lower_lip").y - kVisible);
}

TEST_CASE("AU20 stretches the mouth sideways; AU23 narrows it") {
    Shape rest = restShape();
    auto width = [](const Shape& s) { return s.at("lip_corner_left").x - s.at("lip_corner_right").x; };
    CHECK(width(shapeOf(20)) > width(rest) + 2 * kVisible);
    CHECK(width(shapeOf(23)) < width(rest) - 2 * kVisible);
}

TEST_CASE("AU25 parts the lips; AU26 and AU27 drop the jaw, 27 further") {
    Shape rest = restShape();
    auto gap = [](const Shape& s) { return s.at("upper_inner_lip").y - s.at("lower_inner_lip").y; };
    CHECK(gap(rest) < 0.01f);
    CHECK(gap(shapeOf(25)) > kVisible);
    float chin26 = rest.at("chin").y - shapeOf(26).at("chin").y;
    float chin27 = rest.at("chin").y - shapeOf(27).at("chin").y;
    CHECK(chin26 > 0.8f);
    CHECK(chin27 > chin26 + 0.5f);
    CHECK(gap(shapeOf(26)) > 0.5f);
}
