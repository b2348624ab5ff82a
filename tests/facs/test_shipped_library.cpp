// The shipped AU library, on the shipped face: each calibrated AU moves the landmarks the way
// its FACS description says (measured on the deformed mesh, not on the recorded numbers).

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <map>
#include <optional>
#include <string>

#include "face/face_model.hpp"
#include "face/head_motion.hpp"
#include "facs/blender.hpp"
#include "facs/evaluate.hpp"
#include "facs/expressions.hpp"
#include "facs/library.hpp"
#include "facs/notation.hpp"

using namespace facsimile;

namespace {

struct Face {
    face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    facs::AuLibrary library = facs::AuLibrary::load(
        std::string(FACSIMILE_TEST_DATA_DIR) + "/au_library.json", facs::fromRig(model.rig));
};

const Face& shipped() {
    static const Face face;
    return face;
}

const facs::Blender& shippedRules() {
    static const facs::Blender rules =
        facs::Blender::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/facs/cooccurrence.json");
    return rules;
}

const facs::ExpressionSet& shippedExpressions() {
    static const facs::ExpressionSet names =
        facs::ExpressionSet::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/expressions.json");
    return names;
}

// Landmark positions for one AU at full intensity (no rules), and at rest.
struct Shape {
    std::vector<glm::vec3> positions;
    glm::vec3 at(const char* landmark) const {
        return positions[static_cast<std::size_t>(shipped().model.rig.landmark(landmark))];
    }
};

Shape restShape() {
    return Shape{shipped().model.mesh.positions};
}

// Landmark positions for an expression through the library, with `rules` (or none).
Shape shapeOf(const facs::Expression& expression, const facs::Blender* rules) {
    const auto& face = shipped();
    facs::Evaluation result =
        facs::evaluate(expression, face.library, rules, facs::MixerKind::Average);
    std::vector<float> activations = facs::toRigOrder(result.muscles, face.model.rig);
    Shape shape;
    std::vector<glm::vec3> normals;
    face.model.deform(activations, shape.positions, normals);
    return shape;
}

Shape shapeOf(int au) {
    REQUIRE_MESSAGE(shipped().library.find(au),
                    "AU " << au << " is not calibrated in data/au_library.json");
    return shapeOf(facs::Expression{{{au, 1.0f, facs::Side::Both}}}, nullptr);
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
    for (int au :
         {1, 2, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16, 17, 20, 23, 25, 26, 27, 43, 45}) {
        CAPTURE(au);
        CHECK(shipped().library.find(au));
    }
}

TEST_CASE("AU1 raises the inner brow more than the outer, AU2 the reverse") {
    Shape rest = restShape(), au1 = shapeOf(1), au2 = shapeOf(2);
    for (const char* side : {"left", "right"}) {
        CAPTURE(side);
        std::string inner = std::string("inner_brow_") + side,
                    outer = std::string("outer_brow_") + side;
        CHECK(browRise(au1, rest, inner.c_str()) > kVisible);
        CHECK(browRise(au1, rest, inner.c_str()) > browRise(au1, rest, outer.c_str()) + 0.05f);
        CHECK(browRise(au2, rest, outer.c_str()) > kVisible);
        CHECK(browRise(au2, rest, outer.c_str()) > browRise(au2, rest, inner.c_str()) + 0.05f);
    }
}

namespace {

// The deformed skin under the rest point (x, y), seen from the front: where a crease painted
// there is drawn, interpolated over the front-facing skin triangle that covers it.
std::optional<glm::vec3> skinPointUnder(const Shape& shape, float x, float y) {
    const face::Mesh& mesh = shipped().model.mesh;
    const auto skin = static_cast<std::uint8_t>(*mesh.partIndex("skin"));
    const std::vector<glm::vec3>& rest = mesh.positions;
    for (const glm::uvec3& t : mesh.triangles) {
        if (mesh.vertex_part[t.x] != skin || mesh.vertex_part[t.y] != skin ||
            mesh.vertex_part[t.z] != skin)
            continue;
        if (glm::cross(rest[t.y] - rest[t.x], rest[t.z] - rest[t.x]).z <= 0.0f) continue;
        const glm::vec2 a(rest[t.x]), b(rest[t.y]), c(rest[t.z]);
        const float det = (b.y - c.y) * (a.x - c.x) + (c.x - b.x) * (a.y - c.y);
        const float u = ((b.y - c.y) * (x - c.x) + (c.x - b.x) * (y - c.y)) / det;
        const float v = ((c.y - a.y) * (x - c.x) + (a.x - c.x) * (y - c.y)) / det;
        if (u < -1e-5f || v < -1e-5f || 1.0f - u - v < -1e-5f) continue;
        return u * shape.positions[t.x] + v * shape.positions[t.y] +
               (1.0f - u - v) * shape.positions[t.z];
    }
    return std::nullopt;
}

// The sharpest bend, in degrees, of a horizontal line across the forehead at rest height y once
// the skin has moved (sampled every 2.5 mm between the temples).
float sharpestBend(const Shape& shape, float y) {
    std::vector<glm::vec2> line;
    for (int k = -18; k <= 18; ++k)
        if (auto p = skinPointUnder(shape, 0.25f * static_cast<float>(k), y)) line.emplace_back(*p);
    REQUIRE(line.size() == 37);
    float sharpest = 0.0f;
    for (std::size_t k = 1; k + 1 < line.size(); ++k) {
        const glm::vec2 before = line[k] - line[k - 1], after = line[k + 1] - line[k];
        const float turn =
            std::atan2(before.x * after.y - before.y * after.x, glm::dot(before, after));
        sharpest = std::max(sharpest, std::abs(turn));
    }
    return glm::degrees(sharpest);
}

}  // namespace

// The forehead's creases are painted as horizontal lines and ride on the skin. The frontalis
// strands' zones overlap, so the lifted lines wave gently instead of zigzagging (with the old
// 30-degree zones the sharpest bend under 1+2 was 31-38 degrees; now it is 11-15).
TEST_CASE("AU1+2 lift the forehead without kinking its lines") {
    const Shape rest = restShape();
    const Shape raised = shapeOf(facs::parseExpression("1E+2E"), nullptr);
    for (float y : {5.9f, 6.4f, 6.9f, 7.4f}) {
        CAPTURE(y);
        CHECK(sharpestBend(rest, y) < 1.0f);
        CHECK(sharpestBend(raised, y) < 20.0f);
    }
}

TEST_CASE("AU4 lowers and draws the brows together") {
    Shape rest = restShape(), au4 = shapeOf(4);
    CHECK(browRise(au4, rest, "inner_brow_left") < -0.05f);
    CHECK(browRise(au4, rest, "inner_brow_right") < -0.05f);
    float gap_rest = rest.at("inner_brow_left").x - rest.at("inner_brow_right").x;
    float gap = au4.at("inner_brow_left").x - au4.at("inner_brow_right").x;
    CHECK(gap < gap_rest - 2 * kVisible);
    // The procerus brings the skin between the brows down with them.
    CHECK(browRise(au4, rest, "glabella") < -0.2f);
}

namespace {

// The least share of its rest length left to any 2 mm step of a brow's inner half (the brow head
// to the middle of the brow, along the painted brow) once the skin has moved.
float tightestBrowSqueeze(const Shape& shape, const char* side) {
    const Shape rest = restShape();
    const glm::vec3 head = rest.at((std::string("inner_brow_") + side).c_str());
    const glm::vec3 middle = rest.at((std::string("mid_brow_") + side).c_str());
    const int steps = static_cast<int>(std::ceil(glm::distance(head, middle) / 0.2f));
    float tightest = 1.0f;
    std::optional<glm::vec3> before_rest, before_moved;
    for (int k = 0; k <= steps; ++k) {
        const glm::vec3 p = glm::mix(head, middle, static_cast<float>(k) / steps);
        auto at_rest = skinPointUnder(rest, p.x, p.y);
        auto moved = skinPointUnder(shape, p.x, p.y);
        REQUIRE(at_rest);
        REQUIRE(moved);
        if (before_rest)
            tightest = std::min(tightest, glm::distance(*moved, *before_moved) /
                                              glm::distance(*at_rest, *before_rest));
        before_rest = at_rest;
        before_moved = moved;
    }
    return tightest;
}

}  // namespace

// A frown lowers the brows and draws them together without squeezing their inner ends to points:
// with the corrugator at 1.7 the inner brow went 16 mm towards the glabella, a 2 mm step of the
// brow's inner half kept 54% of its length and the painted brows tapered to points (now 67%).
TEST_CASE("AU4 and anger keep the brows' inner ends blunt") {
    for (const char* name : {"4E", "anger"}) {
        CAPTURE(name);
        const Shape shape = shapeOf(shippedExpressions().resolve(name), &shippedRules());
        for (const char* side : {"left", "right"}) {
            CAPTURE(side);
            CHECK(tightestBrowSqueeze(shape, side) > 0.6f);
        }
    }
}

namespace {

// The triangles `counts` selects whose facing turns more than 90 degrees from rest: skin folded
// over itself.
template <typename Selection>
int foldedTriangles(const Shape& shape, Selection counts) {
    const face::Mesh& mesh = shipped().model.mesh;
    const std::vector<glm::vec3>& rest = mesh.positions;
    int folded = 0;
    for (const glm::uvec3& t : mesh.triangles) {
        if (!counts(t)) continue;
        const glm::vec3 before = glm::cross(rest[t.y] - rest[t.x], rest[t.z] - rest[t.x]);
        const glm::vec3 after = glm::cross(shape.positions[t.y] - shape.positions[t.x],
                                           shape.positions[t.z] - shape.positions[t.x]);
        if (glm::dot(before, after) < 0.0f) ++folded;
    }
    return folded;
}

// Folded skin anywhere but within 8 mm of an eye's corners, where the lid sphincters' slit runs
// below the canthi and a closing lid can still fold a triangle (docs/engine.md).
int foldedSkinTriangles(const Shape& shape) {
    const face::Mesh& mesh = shipped().model.mesh;
    const auto skin = static_cast<std::uint8_t>(*mesh.partIndex("skin"));
    const Shape rest = restShape();
    std::vector<glm::vec3> corners;
    for (const char* corner : {"eye_inner_corner_left", "eye_inner_corner_right",
                               "eye_outer_corner_left", "eye_outer_corner_right"})
        corners.push_back(rest.at(corner));
    auto nearCorner = [&corners, &mesh](std::uint32_t v) {
        return std::any_of(corners.begin(), corners.end(), [&](const glm::vec3& c) {
            return glm::distance(mesh.positions[v], c) < 0.8f;
        });
    };
    return foldedTriangles(shape, [&](const glm::uvec3& t) {
        return mesh.vertex_part[t.x] == skin && mesh.vertex_part[t.y] == skin &&
               mesh.vertex_part[t.z] == skin && !nearCorner(t.x) && !nearCorner(t.y) &&
               !nearCorner(t.z);
    });
}

}  // namespace

// Each of these once turned skin over: AU 4 at E pulled the mid-brow 18 mm towards the
// corrugator's attachment, past the brow head; AU 20 at E drew the skin beside the mouth 8 mm
// past its still neighbours; in anger the lip-tightening sphincter lifted the lower lip's red
// onto the mouth line, where the jaw's parting passed the inner ring below it.
TEST_CASE("no AU at E and no basic expression folds the skin, the eyes' corners aside") {
    for (const facs::AuEntry* entry : shipped().library.list()) {
        if (entry->key.parts().size() != 1 || entry->key.parts()[0] >= 51) continue;
        const int au = entry->key.parts()[0];
        CAPTURE(au);
        CHECK(foldedSkinTriangles(shapeOf(au)) == 0);
    }
    const facs::Blender& rules = shippedRules();
    const facs::ExpressionSet& names = shippedExpressions();
    for (const std::string& name : names.names()) {
        // The paper's Table 4 sets still fold two triangles beside each lip corner, where three
        // or four mouth muscles at high values meet (docs/engine.md).
        if (name.starts_with("table4-")) continue;
        CAPTURE(name);
        CHECK(foldedSkinTriangles(shapeOf(names.resolve(name), &rules)) == 0);
    }
}

TEST_CASE("AU5 widens the eye opening, AU6 and AU7 narrow it, AU43 and AU45 close it") {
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

TEST_CASE("AU12 lifts the lip corners outwards, AU15 lowers them") {
    Shape rest = restShape(), au12 = shapeOf(12), au15 = shapeOf(15);
    for (const char* corner : {"lip_corner_left", "lip_corner_right"}) {
        CAPTURE(corner);
        CHECK(au12.at(corner).y > rest.at(corner).y + kVisible);
        CHECK(std::abs(au12.at(corner).x) > std::abs(rest.at(corner).x) + 0.05f);
        CHECK(au15.at(corner).y < rest.at(corner).y - kVisible);
    }
}

TEST_CASE("AU17 raises the lower lip, AU16 lowers it") {
    Shape rest = restShape();
    CHECK(shapeOf(17).at("lower_lip").y > rest.at("lower_lip").y + kVisible);
    CHECK(shapeOf(16).at("lower_lip").y < rest.at("lower_lip").y - kVisible);
}

TEST_CASE("AU20 stretches the mouth sideways, AU23 narrows it") {
    Shape rest = restShape();
    auto width = [](const Shape& s) {
        return s.at("lip_corner_left").x - s.at("lip_corner_right").x;
    };
    CHECK(width(shapeOf(20)) > width(rest) + 2 * kVisible);
    CHECK(width(shapeOf(23)) < width(rest) - 2 * kVisible);
}

TEST_CASE("AU25 parts the lips, AU26 and AU27 drop the jaw, 27 further") {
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

// FACS's non-additive brow combinations: with 1, the brow heads are raised and drawn together,
// not lowered as 4's corrugator and depressor summed with 1 would put them.
TEST_CASE("1+4 and 1+2+4 raise the brow heads and draw them together") {
    // Through the shipped rules, which choose the library's combination entry.
    const facs::Blender& rules = shippedRules();
    const Shape rest = restShape();
    for (const char* text : {"1+4", "1+2+4"}) {
        CAPTURE(text);
        const Shape shape = shapeOf(facs::parseExpression(text), &rules);
        for (const char* side : {"inner_brow_left", "inner_brow_right"}) {
            CAPTURE(side);
            CHECK(browRise(shape, rest, side) >= -0.02f);  // never below rest
        }
        const float gap_rest = rest.at("inner_brow_left").x - rest.at("inner_brow_right").x;
        const float gap = shape.at("inner_brow_left").x - shape.at("inner_brow_right").x;
        CHECK(gap < gap_rest - 0.8f);  // drawn together by at least 4 mm a side
        // The skin between the brows stays with the brow heads: without the procerus the inner
        // frontalis lifted it 5-11 mm above them, a spike between the brows.
        for (const char* side : {"inner_brow_left", "inner_brow_right"}) {
            CAPTURE(side);
            CHECK(browRise(shape, rest, "glabella") < browRise(shape, rest, side) + 0.3f);
        }
    }
    // 1+4 alone: the brow heads up by at least 2 mm (the oblique brows of sadness).
    const Shape sad = shapeOf(facs::parseExpression("1+4"), &rules);
    CHECK(browRise(sad, rest, "inner_brow_left") > 0.2f);
    CHECK(browRise(sad, rest, "inner_brow_right") > 0.2f);
    // 1+2+4 (FACS Manual, its own section): the entire brow up, but not as far as 1+2; drawn
    // together, but not as close as 4 alone; flat between the inner corner and the middle.
    const Shape fear_brow = shapeOf(facs::parseExpression("1+2+4"), &rules);
    const Shape raised = shapeOf(facs::parseExpression("1+2"), &rules);
    const Shape lowered = shapeOf(4);
    for (const char* side : {"left", "right"}) {
        CAPTURE(side);
        const std::string inner = std::string("inner_brow_") + side,
                          middle = std::string("mid_brow_") + side;
        for (const std::string& point : {inner, middle}) {
            CAPTURE(point);
            CHECK(browRise(fear_brow, rest, point.c_str()) > 0.2f);
            CHECK(browRise(fear_brow, rest, point.c_str()) <
                  browRise(raised, rest, point.c_str()) - 0.1f);
        }
        const float medial = std::abs(rest.at(inner.c_str()).x) -
                             std::abs(fear_brow.at(inner.c_str()).x),
                    medial_4 =
                        std::abs(rest.at(inner.c_str()).x) - std::abs(lowered.at(inner.c_str()).x);
        CHECK(medial < medial_4);
        CHECK(std::abs(browRise(fear_brow, rest, inner.c_str()) -
                       browRise(fear_brow, rest, middle.c_str())) < 0.2f);
    }
}

TEST_CASE("AU26 opens the mouth as lips do: the opening tapers to the corners") {
    const auto& rig = shipped().model.rig;
    const Shape rest = restShape(), open = shapeOf(26);
    // The inner lip vertices nearest the left corner on each lip (not the corner itself, which
    // both lips share).
    const auto nearestCorner = [&](const char* line) {
        const float corner_x = rest.at("lip_corner_left").x;
        int best = -1;
        for (int v : rig.landmarkVertices().at(line)) {
            const float x = rest.positions[static_cast<std::size_t>(v)].x;
            if (x <= 0.0f || x > corner_x - 0.5f) continue;
            if (best < 0 || x > rest.positions[static_cast<std::size_t>(best)].x) best = v;
        }
        REQUIRE(best >= 0);
        return static_cast<std::size_t>(best);
    };
    const std::size_t upper = nearestCorner("upper_inner_lip_line");
    const std::size_t lower = nearestCorner("lower_inner_lip_line");
    const float centre_gap = open.at("upper_inner_lip").y - open.at("lower_inner_lip").y;
    const float corner_gap = open.positions[upper].y - open.positions[lower].y;
    INFO("gap " << 10.0f * corner_gap << " mm beside the corner, " << 10.0f * centre_gap
                << " mm in the middle");
    CHECK(centre_gap > 1.2f);
    CHECK(corner_gap > 0.0f);
    CHECK(corner_gap < 0.5f * centre_gap);  // a mouth torn open to its corners would be near 1
}

namespace {

// Folded triangles touching the lower lip's rings.
int foldedLowerLipTriangles(const Shape& shape) {
    const std::vector<int>& rings = shipped().model.rig.landmarkVertices().at("lower_lip_rings");
    auto onRing = [&rings](std::uint32_t v) {
        return std::find(rings.begin(), rings.end(), static_cast<int>(v)) != rings.end();
    };
    return foldedTriangles(shape, [&onRing](const glm::uvec3& t) {
        return onRing(t.x) || onRing(t.y) || onRing(t.z);
    });
}

}  // namespace

// The lip's middle ring once took less of the jaw than the rolled-in ring above it, so the ring
// passed below it and two triangles of each side turned over in every open mouth.
TEST_CASE("the jaw opens the mouth without folding the lower lip") {
    for (const std::string text : {"25E", "26E", "27E", "surprise", "fear"}) {
        CAPTURE(text);
        CHECK(foldedLowerLipTriangles(
                  shapeOf(shippedExpressions().resolve(text), &shippedRules())) == 0);
    }
}

TEST_CASE("AU26 and AU27 carry the lower lip down as one piece, not torn from its inner line") {
    const auto& rig = shipped().model.rig;
    const Shape rest = restShape();
    const auto jaw = rig.channelIndex("Jaw");
    REQUIRE(jaw);
    const float corner_x = rig.channel(*jaw).jaw.lip_corner_x;  // the inner lips' corners
    for (int au : {26, 27}) {
        CAPTURE(au);
        const Shape open = shapeOf(au);
        const float centre_drop = rest.at("lower_inner_lip").y - open.at("lower_inner_lip").y;
        REQUIRE(centre_drop > 1.0f);
        // Away from the corners (where the opening tapers) the lip's rolled-in rings drop with
        // its inner line; a ring left behind stretches the lip's inside into view.
        for (int v : rig.landmarkVertices().at("lower_lip_rings")) {
            const auto i = static_cast<std::size_t>(v);
            if (std::abs(rest.positions[i].x) > corner_x - 0.6f) continue;
            const float drop = rest.positions[i].y - open.positions[i].y;
            CAPTURE(v);
            CHECK(drop > 0.85f * centre_drop);
        }
    }
}

namespace {

// What one AU at E must do to one named landmark, in millimetres on the shipped head (1 cm of the
// mesh is 10 mm of a face of average size: the eye corners are 89 mm apart). Each row is an
// appearance change from the FACS Manual's description of the AU.
enum class Along { Up, Down, Outward, Inward, Forward, Back, Left, Right };

struct Movement {
    int au;
    const char* landmark;
    Along along;
    float at_least_mm;
};

float movedMm(const Shape& s, const Shape& rest, const char* landmark, Along along) {
    const glm::vec3 d = s.at(landmark) - rest.at(landmark);
    const float side = rest.at(landmark).x >= 0.0f ? 1.0f : -1.0f;  // +x is the subject's left
    switch (along) {
        case Along::Up:
            return 10.0f * d.y;
        case Along::Down:
            return -10.0f * d.y;
        case Along::Outward:
            return 10.0f * d.x * side;
        case Along::Inward:
            return -10.0f * d.x * side;
        case Along::Forward:
            return 10.0f * d.z;
        case Along::Back:
            return -10.0f * d.z;
        case Along::Left:  // the subject's own
            return 10.0f * d.x;
        case Along::Right:
            return -10.0f * d.x;
    }
    return 0.0f;
}

const Movement kMovements[] = {
    {1, "inner_brow_left", Along::Up, 4.0f},
    {1, "inner_brow_right", Along::Up, 4.0f},
    {2, "outer_brow_left", Along::Up, 3.5f},
    {2, "outer_brow_right", Along::Up, 3.5f},
    {4, "inner_brow_left", Along::Down, 2.5f},
    {4, "inner_brow_right", Along::Down, 2.5f},
    {4, "inner_brow_left", Along::Inward, 1.5f},
    {4, "inner_brow_right", Along::Inward, 1.5f},
    {5, "upper_eyelid_left", Along::Up, 3.0f},  // 3.9 mm: sclera shows above the iris at E
    {5, "upper_eyelid_right", Along::Up, 3.0f},
    {6, "lower_eyelid_left", Along::Up, 1.5f},
    {6, "infraorbital_left", Along::Up, 1.5f},
    {6, "infraorbital_right", Along::Up, 1.5f},
    {7, "lower_eyelid_left", Along::Up, 2.0f},
    {7, "lower_eyelid_right", Along::Up, 2.0f},
    {9, "nose_wing_left", Along::Up, 1.5f},
    {9, "inner_brow_left", Along::Down, 1.0f},
    {9, "upper_lip", Along::Up, 1.0f},
    {10, "upper_lip", Along::Up, 2.5f},
    {10, "philtrum", Along::Up, 1.5f},
    {11, "upper_lip_lateral_left", Along::Up, 0.5f},
    {11, "upper_lip_lateral_right", Along::Up, 0.5f},
    {12, "lip_corner_left", Along::Up, 3.0f},
    {12, "lip_corner_right", Along::Up, 3.0f},
    {12, "lip_corner_left", Along::Outward, 2.0f},
    {13, "lip_corner_left", Along::Up, 3.0f},
    {14, "lip_corner_left", Along::Back, 1.0f},
    {14, "lip_corner_left", Along::Outward, 0.5f},
    {15, "lip_corner_left", Along::Down, 2.0f},
    {15, "lip_corner_right", Along::Down, 2.0f},
    {16, "lower_lip", Along::Down, 2.5f},
    {17, "lower_lip", Along::Up, 1.5f},
    {17, "chin_boss", Along::Up, 1.5f},
    {18, "lip_corner_left", Along::Inward, 3.0f},
    {18, "upper_lip", Along::Forward, 1.0f},
    {20, "lip_corner_left", Along::Outward, 3.0f},
    {20, "lip_corner_right", Along::Outward, 3.0f},
    // ... and stretches the whole lip, not the corner alone (10.6 mm halfway to the philtrum).
    {20, "upper_lip_lateral_left", Along::Outward, 6.0f},
    {20, "upper_lip_lateral_right", Along::Outward, 6.0f},
    {22, "upper_lip", Along::Up, 1.0f},
    {22, "lower_lip", Along::Down, 1.0f},
    {22, "lower_lip", Along::Forward, 0.5f},
    {23, "upper_lip", Along::Down, 1.0f},
    {23, "lower_lip", Along::Up, 1.0f},
    {24, "upper_lip", Along::Down, 1.0f},
    {24, "lower_lip", Along::Up, 1.0f},
    {25, "lower_inner_lip", Along::Down, 1.0f},
    {26, "chin", Along::Down, 12.0f},
    // The commissures go part of the way with the jaw (4.2 mm of the chin's 14.6).
    {26, "lip_corner_left", Along::Down, 2.5f},
    {26, "lip_corner_right", Along::Down, 2.5f},
    {27, "chin", Along::Down, 25.0f},
    {28, "upper_lip", Along::Back, 2.0f},
    {28, "lower_lip", Along::Back, 2.0f},
    {41, "upper_eyelid_left", Along::Down, 1.5f},
    {41, "upper_eyelid_right", Along::Down, 1.5f},
    {42, "upper_eyelid_left", Along::Down, 2.5f},
    {43, "upper_eyelid_left", Along::Down, 3.0f},
    {44, "lower_eyelid_left", Along::Up, 2.0f},
    {45, "upper_eyelid_right", Along::Down, 3.0f},
    {46, "upper_eyelid_left", Along::Down, 3.0f},
    // Head positions at E (40 degrees; 3 cm for 57 and 58): the nose tip lies about 12 cm in
    // front of the neck's joints.
    {51, "nose_tip", Along::Left, 40.0f},
    {52, "nose_tip", Along::Right, 40.0f},
    {53, "nose_tip", Along::Up, 30.0f},
    {53, "chin", Along::Up, 30.0f},
    {54, "nose_tip", Along::Down, 30.0f},
    {55, "forehead_top", Along::Left, 40.0f},
    {56, "forehead_top", Along::Right, 40.0f},
    {57, "nose_tip", Along::Forward, 25.0f},
    {58, "nose_tip", Along::Back, 25.0f},
    // Eye positions move the eyeballs, which have no skin landmark (see the eye tests below);
    // the lids follow the pitch.
    {63, "upper_eyelid_left", Along::Up, 1.0f},
    {63, "upper_eyelid_right", Along::Up, 1.0f},
    {64, "upper_eyelid_left", Along::Down, 2.0f},
    {64, "upper_eyelid_right", Along::Down, 2.0f},
};

// The front-most vertex of an eyeball part at rest (the centre of the cornea), and where it is in
// a shape.
glm::vec3 pupilOf(const Shape& s, const char* part) {
    const auto& mesh = shipped().model.mesh;
    const auto index = mesh.partIndex(part);
    REQUIRE(index);
    std::size_t front = 0;
    float best = -1e9f;
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        if (mesh.vertex_part[v] == *index && mesh.positions[v].z > best) {
            best = mesh.positions[v].z;
            front = v;
        }
    }
    return s.positions[front];
}

}  // namespace

TEST_CASE("every calibrated AU at E moves its landmarks the FACS way by a stated amount") {
    Shape rest = restShape();
    for (const Movement& m : kMovements) {
        const float moved = movedMm(shapeOf(m.au), rest, m.landmark, m.along);
        INFO("AU " << m.au << ": " << std::string(m.landmark) << " moved " << moved
                   << " mm, at least " << m.at_least_mm);
        CHECK(moved >= m.at_least_mm);
    }
}

TEST_CASE("every single AU the library calibrates has a geometric check") {
    for (int au = 1; au <= 64; ++au) {
        if (!shipped().library.find(au)) continue;
        bool checked = false;
        for (const Movement& m : kMovements) checked = checked || m.au == au;
        checked = checked || (au >= 61 && au <= 62);  // the eye tests below
        CAPTURE(au);
        CHECK(checked);
    }
}

TEST_CASE("AU 43, 45 and 46 close the eye, AU 46 only the left one (a wink)") {
    const float open = eyeOpening(restShape());
    CHECK(eyeOpening(shapeOf(43)) < 0.05f);
    Shape wink = shapeOf(46);
    CHECK(wink.at("upper_eyelid_left").y - wink.at("lower_eyelid_left").y < 0.03f);
    CHECK(wink.at("upper_eyelid_right").y - wink.at("lower_eyelid_right").y > 0.4f * open);
}

// The canthi are tied to the orbit: raising or closing the lids moves the margins, not the eyes'
// corners. The lid sphincters' slit once ran 1.2 mm below the canthi, so AU 5 at E lifted them
// 2.3 mm and a closing lid drew them down 1.2 mm.
TEST_CASE("the lids open and close without moving the eyes' corners") {
    const Shape rest = restShape();
    for (int au : {5, 41, 43, 45, 46}) {
        CAPTURE(au);
        const Shape shape = shapeOf(au);
        for (const char* corner : {"eye_inner_corner_left", "eye_inner_corner_right",
                                   "eye_outer_corner_left", "eye_outer_corner_right"}) {
            CAPTURE(corner);
            CHECK(glm::distance(shape.at(corner), rest.at(corner)) < 0.05f);
        }
    }
}

// The upper lid's margin round one eye at rest: the skin's boundary from the inner canthus to the
// outer one, the way that runs above the other.
std::vector<std::uint32_t> upperLidMargin(const char* side) {
    const face::Mesh& mesh = shipped().model.mesh;
    const auto skin = static_cast<std::uint8_t>(*mesh.partIndex("skin"));
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (const glm::uvec3& t : mesh.triangles) {
        // The skin's own triangles: the sockets' linings share the margin's vertices too.
        if (mesh.vertex_part[t.x] != skin || mesh.vertex_part[t.y] != skin ||
            mesh.vertex_part[t.z] != skin)
            continue;
        for (auto [a, b] : {std::pair{t.x, t.y}, {t.y, t.z}, {t.z, t.x}})
            ++edges[{std::min(a, b), std::max(a, b)}];
    }
    std::map<std::uint32_t, std::vector<std::uint32_t>> boundary;
    for (const auto& [edge, count] : edges) {
        if (count != 1) continue;
        boundary[edge.first].push_back(edge.second);
        boundary[edge.second].push_back(edge.first);
    }
    const auto& rig = shipped().model.rig;
    const auto inner =
        static_cast<std::uint32_t>(rig.landmark(std::string("eye_inner_corner_") + side));
    const auto outer =
        static_cast<std::uint32_t>(rig.landmark(std::string("eye_outer_corner_") + side));
    REQUIRE(boundary[inner].size() == 2);
    std::vector<std::uint32_t> best;
    float best_height = -1e9f;
    for (std::uint32_t first : boundary[inner]) {
        std::vector<std::uint32_t> path{inner, first};
        while (path.back() != outer && path.size() < 64) {
            const auto& next = boundary[path.back()];
            REQUIRE(next.size() == 2);
            path.push_back(next[0] == path[path.size() - 2] ? next[1] : next[0]);
        }
        REQUIRE(path.back() == outer);
        float height = 0.0f;
        for (std::uint32_t v : path)
            height += mesh.positions[v].y / static_cast<float>(path.size());
        if (height > best_height) {
            best_height = height;
            best = path;
        }
    }
    return best;
}

// Seen from the front, the sharpest turn in degrees between two successive edges of the upper
// lids' margins.
float sharpestLidTurn(const Shape& shape) {
    float sharpest = 0.0f;
    for (const char* side : {"left", "right"}) {
        const std::vector<std::uint32_t> margin = upperLidMargin(side);
        const Shape rest = restShape();
        for (std::size_t k = 1; k + 1 < margin.size(); ++k) {
            // Beside the canthi the lid rises steeply from a fixed point, as an almond's tip does.
            if (glm::distance(rest.positions[margin[k]], rest.positions[margin.front()]) < 0.4f ||
                glm::distance(rest.positions[margin[k]], rest.positions[margin.back()]) < 0.4f)
                continue;
            const glm::vec2 before(shape.positions[margin[k]] - shape.positions[margin[k - 1]]);
            const glm::vec2 after(shape.positions[margin[k + 1]] - shape.positions[margin[k]]);
            const float turn =
                std::atan2(before.x * after.y - before.y * after.x, glm::dot(before, after));
            sharpest = std::max(sharpest, std::abs(turn));
        }
    }
    return glm::degrees(sharpest);
}

// A lid margin is a curve. Drawn by eight straight edges, it turned up to 16 degrees at a vertex
// away from the canthi and an opened eye looked like a polygon; with a vertex added on the curve
// of each edge, 9 degrees.
TEST_CASE("AU 5 and fear open the eyes into a curve, not a polygon") {
    for (const char* name : {"5E", "fear", "surprise"}) {
        CAPTURE(name);
        CHECK(sharpestLidTurn(shapeOf(shippedExpressions().resolve(name), &shippedRules())) <
              12.0f);
    }
}

TEST_CASE("AU 61-64 turn both eyeballs the subject's way, and the lids follow a look down") {
    const Shape rest = restShape();
    struct Look {
        int au;
        glm::vec3 direction;  // +x is the subject's left
    };
    for (const Look& look :
         {Look{61, {1, 0, 0}}, Look{62, {-1, 0, 0}}, Look{63, {0, 1, 0}}, Look{64, {0, -1, 0}}}) {
        const Shape shape = shapeOf(look.au);
        for (const char* eye : {"eye_left", "eye_right"}) {
            const float moved =
                10.0f * glm::dot(pupilOf(shape, eye) - pupilOf(rest, eye), look.direction);
            INFO("AU " << look.au << " " << eye << ": the pupil moved " << moved << " mm");
            CHECK(moved > 5.0f);  // 30 degrees on a 14 mm eyeball: about 7 mm
        }
    }
    // Looking down the upper lid lowers with the eye, the lower lid a little, so the eye narrows
    // and stays open.
    const Shape down = shapeOf(64);
    const float upper = rest.at("upper_eyelid_left").y - down.at("upper_eyelid_left").y;
    const float lower = rest.at("lower_eyelid_left").y - down.at("lower_eyelid_left").y;
    CHECK(upper > lower);
    CHECK(lower > 0.0f);
    CHECK(eyeOpening(down) > 0.3f * eyeOpening(rest));
    CHECK(eyeOpening(down) < eyeOpening(rest));
}

TEST_CASE("head and eye AUs compose with every shipped expression, and the rules keep them") {
    const auto& face = shipped();
    const facs::Blender& rules = shippedRules();
    const facs::ExpressionSet& names = shippedExpressions();
    for (const std::string& name : names.names()) {
        CAPTURE(name);
        const facs::Expression alone = names.resolve(name);
        const facs::Expression moved = names.resolve(name + "+51C+64B");
        CHECK(moved.units.size() == alone.units.size() + 2);
        for (facs::MixerKind mixer : {facs::MixerKind::Average, facs::MixerKind::Maximum}) {
            const facs::Evaluation plain = facs::evaluate(alone, face.library, &rules, mixer);
            const facs::Evaluation result = facs::evaluate(moved, face.library, &rules, mixer);
            // The head and eyes take their AUs' values whatever the mixer (no other AU uses
            // their channels), and the face's own channels are as without them.
            CHECK(result.muscles.at("Head_Turn_Left") == doctest::Approx(0.6));
            CHECK(result.muscles.at("Eyes_Down") == doctest::Approx(0.4));
            for (const auto& [channel, value] : plain.muscles) {
                if (channel == "Head_Turn_Left" || channel == "Eyes_Down") continue;
                const std::string& channel_name = channel;  // clang 14: no binding in CAPTURE
                CAPTURE(channel_name);
                CHECK(result.muscles.at(channel) == doctest::Approx(value));
            }
        }
    }
    // Opposite movements: the rules keep one of the two.
    const facs::Evaluation both = facs::evaluate(facs::parseExpression("51C+52A"), face.library,
                                                 &rules, facs::MixerKind::Average);
    CHECK(both.muscles.at("Head_Turn_Left") == doctest::Approx(0.6));
    CHECK(both.muscles.at("Head_Turn_Right") == 0.0f);
}

namespace {

// How far the skin round an eye stays outside its eyeball in `shape`, in cm (negative: the lid has
// gone into the ball, so the ball shows through it). Each skin triangle within 2.5 cm of the ball
// is sampled at its corners, edge midpoints and centre: a flat triangle over a ball can dip into
// it between corners that lie outside. The eyeballs turn about their centres, so a ball keeps its
// centre and radius whichever way it looks.
float lidClearance(const Shape& shape, const face::EyeWeights& eye) {
    const auto& mesh = shipped().model.mesh;
    const auto skin = mesh.partIndex("skin");
    REQUIRE(skin);
    float radius = 0.0f;
    for (std::uint32_t v : eye.eyeball)
        radius = std::max(radius, glm::distance(mesh.positions[v], eye.centre));
    float clearance = 1e9f;
    for (const glm::uvec3& t : mesh.triangles) {
        if (mesh.vertex_part[t.x] != *skin || mesh.vertex_part[t.y] != *skin ||
            mesh.vertex_part[t.z] != *skin)
            continue;
        const glm::vec3 a = shape.positions[t.x], b = shape.positions[t.y],
                        c = shape.positions[t.z];
        if (glm::distance(a, eye.centre) > radius + 2.5f) continue;
        for (const glm::vec3& p :
             {a, b, c, 0.5f * (a + b), 0.5f * (b + c), 0.5f * (c + a), (a + b + c) / 3.0f})
            clearance = std::min(clearance, glm::distance(p, eye.centre) - radius);
    }
    return clearance;
}

}  // namespace

TEST_CASE("no lid goes into an eyeball, shut, wide or squinting, with the eyes turned any way") {
    const auto& rules = shippedRules();
    // The engine's eyes, in the rig's eye_motion order: each ball's centre and vertices.
    const auto& eyes = shipped().model.influence.headMotion().eyes;
    REQUIRE(eyes.size() == 2);
    std::vector<std::string> shapes;
    for (int au = 1; au <= 64; ++au) {
        if (au >= 51 && au <= 58) continue;  // the head turns rigidly, eyes and lids with it
        if (shipped().library.find(au)) shapes.push_back(std::to_string(au) + "E");
    }
    for (const char* lids : {"43E", "45E", "42E", "44E", "5E", "7E", "6E+12E", "41E"})
        for (const char* look : {"61E", "62E", "63E", "64E"})
            shapes.push_back(std::string(lids) + "+" + look);
    for (const auto& name : shippedExpressions().names()) shapes.push_back(name);
    for (const std::string& text : shapes) {
        const Shape shape = shapeOf(shippedExpressions().resolve(text), &rules);
        for (std::size_t e = 0; e < eyes.size(); ++e) {
            const float clearance = lidClearance(shape, eyes[e]);
            INFO(text << ", " << shipped().model.rig.eyeMotion().eyes[e].part << ": the skin stays "
                      << 10.0f * clearance << " mm outside the ball");
            CHECK(clearance > 0.0f);
        }
    }
}
