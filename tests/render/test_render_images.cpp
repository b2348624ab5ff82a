// Image tests: the face rendered offscreen (Mesa's software OpenGL, EGL surfaceless).

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <utility>

#include "face/face_model.hpp"
#include "render/offscreen_renderer.hpp"

using namespace facsimile;

namespace {

const face::FaceModel& shippedFace() {
    static const face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    return model;
}

bool isSkinLike(const render::Image& image, int x, int y) {
    const auto* p = &image.rgba[(static_cast<std::size_t>(y) * image.width + x) * 4];
    return p[0] > 110 && p[0] > p[2] + 20;
}

glm::ivec2 project(const render::OrbitCamera& camera, glm::vec3 point, int width, int height) {
    glm::vec4 clip = camera.projection(static_cast<float>(width) / height) * camera.view() *
                     glm::vec4(point, 1.0f);
    glm::vec3 ndc = glm::vec3(clip) / clip.w;
    return {static_cast<int>((ndc.x * 0.5f + 0.5f) * width),
            static_cast<int>((0.5f - ndc.y * 0.5f) * height)};
}

// Mean brightness (0..255) of a 5x5 square `down_cm` below and `across_cm` to the subject's left
// of `point`, where `camera` shows it in `image`; the square must lie inside the image.
double brightnessAt(const render::Image& image, const render::OrbitCamera& camera, glm::vec3 point,
                    float down_cm = 0.0f, float across_cm = 0.0f) {
    const glm::ivec2 at = project(camera, point, image.width, image.height);
    const glm::ivec2 below = project(camera, point - glm::vec3(0, 1, 0), image.width, image.height);
    const float pixels_per_cm = static_cast<float>(below.y - at.y);
    const int cx = at.x + static_cast<int>(across_cm * pixels_per_cm);
    const int cy = at.y + static_cast<int>(down_cm * pixels_per_cm);
    REQUIRE(cx - 2 >= 0);
    REQUIRE(cx + 2 < image.width);
    REQUIRE(cy - 2 >= 0);
    REQUIRE(cy + 2 < image.height);
    double sum = 0.0;
    int count = 0;
    for (int y = cy - 2; y <= cy + 2; ++y) {
        for (int x = cx - 2; x <= cx + 2; ++x) {
            const auto* p = &image.rgba[(static_cast<std::size_t>(y) * image.width + x) * 4];
            sum += p[0] + p[1] + p[2];
            ++count;
        }
    }
    return sum / count / 3.0;
}

// The same, about a landmark of the rest face.
double brightnessNear(const render::Image& image, const face::FaceModel& model,
                      const render::OrbitCamera& camera, const char* landmark, float down_cm = 0.0f,
                      float across_cm = 0.0f) {
    return brightnessAt(
        image, camera, model.mesh.positions[static_cast<std::size_t>(model.rig.landmark(landmark))],
        down_cm, across_cm);
}

}  // namespace

TEST_CASE(
    "neutral and jaw-open renders differ in the mouth region, the face fills the frame sensibly") {
    const auto& model = shippedFace();
    render::OffscreenRenderer renderer(model);
    constexpr int kWidth = 320, kHeight = 240;
    auto camera = render::OrbitCamera::preset(render::ViewPreset::Front);
    std::vector<float> neutral(model.rig.channelCount(), 0.0f);
    std::vector<float> open = neutral;
    open[*model.rig.channelIndex("Jaw")] = 1.0f;
    render::Image a = renderer.render(neutral, camera, {}, kWidth, kHeight);
    render::Image b = renderer.render(open, camera, {}, kWidth, kHeight);
    REQUIRE(a.width == kWidth);
    REQUIRE(a.rgba.size() == b.rgba.size());

    int skin = 0;
    for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x < kWidth; ++x) skin += isSkinLike(a, x, y);
    }
    double coverage = static_cast<double>(skin) / (kWidth * kHeight);
    // The portrait frame holds the whole head: hair, neck and background take most of it.
    CHECK(coverage > 0.15);
    CHECK(coverage < 0.8);

    // Pixels that change between the two, inside and outside a box around the mouth.
    glm::vec3 mouth =
        model.mesh.positions[static_cast<std::size_t>(model.rig.landmark("lower_inner_lip"))];
    glm::ivec2 centre = project(camera, mouth, kWidth, kHeight);
    int inside = 0, outside = 0;
    for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x < kWidth; ++x) {
            std::size_t i = (static_cast<std::size_t>(y) * kWidth + x) * 4;
            int diff = std::abs(a.rgba[i] - b.rgba[i]) + std::abs(a.rgba[i + 1] - b.rgba[i + 1]) +
                       std::abs(a.rgba[i + 2] - b.rgba[i + 2]);
            if (diff < 40) continue;
            bool near_mouth = std::abs(x - centre.x) < kWidth / 6 && y > centre.y - kHeight / 20 &&
                              y < centre.y + kHeight / 4;
            (near_mouth ? inside : outside)++;
        }
    }
    CHECK(inside > 300);
    CHECK(outside < inside / 4);
    // The upper face does not change at all.
    glm::ivec2 eye = project(
        camera,
        model.mesh.positions[static_cast<std::size_t>(model.rig.landmark("upper_eyelid_left"))],
        kWidth, kHeight);
    std::size_t e = (static_cast<std::size_t>(eye.y) * kWidth + eye.x) * 4;
    CHECK(a.rgba[e] == b.rgba[e]);
}

TEST_CASE("overlays and views render without error and change the picture") {
    const auto& model = shippedFace();
    render::OffscreenRenderer renderer(model);
    std::vector<float> neutral(model.rig.channelCount(), 0.0f);
    auto front = render::OrbitCamera::preset(render::ViewPreset::Front);
    render::Image plain = renderer.render(neutral, front, {}, 160, 120);
    render::RenderOptions overlay;
    overlay.muscle_overlay = true;
    overlay.wireframe = true;
    render::Image lined = renderer.render(neutral, front, overlay, 160, 120);
    CHECK(plain.rgba != lined.rgba);
    render::Image side = renderer.render(
        neutral, render::OrbitCamera::preset(render::ViewPreset::Left), {}, 160, 120);
    CHECK(plain.rgba != side.rgba);
}

TEST_CASE("PNG files are written whole or not at all") {
    auto dir = std::filesystem::temp_directory_path() / "facsimile-png-test";
    std::filesystem::create_directories(dir);
    render::Image image{2, 2, std::vector<std::uint8_t>(16, 200)};
    render::writePng(dir / "a.png", image);
    render::Image back = render::readPng(dir / "a.png");
    CHECK(back.width == 2);
    CHECK(back.rgba == image.rgba);
    // A folder where the file should be: the write fails, says why, and leaves no temporary file.
    std::filesystem::create_directories(dir / "taken.png");
    CHECK_THROWS_AS(render::writePng(dir / "taken.png", image), render::ImageError);
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        CHECK(entry.path().filename().string().find(".tmp-") == std::string::npos);
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("the inside of an open mouth shows no glassy streak of the key light's highlight") {
    // Lit like skin, the mouth's back wall showed a pale vertical streak (23 and 39 pixels here):
    // the key light reaches in only as far as the opening lets it.
    const auto& model = shippedFace();
    render::OffscreenRenderer renderer(model);
    constexpr int kSize = 800;
    // Fear's mouth: the jaw dropped, the lips stretched sideways (the shipped library's channels).
    std::vector<float> open(model.rig.channelCount(), 0.0f);
    for (const auto& [channel, value] : {std::pair{"Jaw", 0.5f},
                                         {"Left_Risorius", 1.2f},
                                         {"Right_Risorius", 1.2f},
                                         {"Left_Angular_Depressor", 0.45f},
                                         {"Right_Angular_Depressor", 0.45f},
                                         {"Orbicularis_Oris_Marginal", 0.35f}})
        open[*model.rig.channelIndex(channel)] = value;
    std::vector<glm::vec3> positions, normals;
    model.deform(open, positions, normals);
    const auto at = [&](const char* landmark) {
        return positions[static_cast<std::size_t>(model.rig.landmark(landmark))];
    };
    for (auto view : {render::ViewPreset::Front, render::ViewPreset::ThreeQuarter}) {
        CAPTURE(static_cast<int>(view));
        const auto camera = render::OrbitCamera::preset(view);
        const render::Image image = renderer.render(open, camera, {}, kSize, kSize);
        // The middle of the opening: a third of the way in from each inner lip, as wide as high.
        const glm::ivec2 top = project(camera, at("upper_inner_lip"), kSize, kSize);
        const glm::ivec2 bottom = project(camera, at("lower_inner_lip"), kSize, kSize);
        const int height = bottom.y - top.y;
        REQUIRE(height > 15);
        int pixels = 0, greyish = 0;
        for (int y = top.y + height / 3; y < bottom.y - height / 3; ++y) {
            for (int x = top.x - height / 2; x < top.x + height / 2; ++x) {
                const auto* p = &image.rgba[(static_cast<std::size_t>(y) * kSize + x) * 4];
                ++pixels;
                // A highlight is pale grey where the cavity is a deep red and the lips pink.
                const int high = std::max({p[0], p[1], p[2]}), low = std::min({p[0], p[1], p[2]});
                if (high > 70 && low > 0.7 * high) ++greyish;
            }
        }
        INFO(greyish << " of " << pixels << " pixels in the opening's middle are pale");
        CHECK(pixels > 200);
        CHECK(greyish < pixels / 100);
    }
}

TEST_CASE("no look into an eye reaches through the head to the backdrop") {
    // The lid margins lie 4 to 8 mm in front of the eyeballs, and back faces are culled, so a look
    // past a ball's edge went through the head: a wedge of backdrop at each inner corner, a wide
    // one in three-quarter view. The sockets' linings close it, and follow the lids.
    const auto& model = shippedFace();
    render::OffscreenRenderer renderer(model);
    constexpr int kSize = 640;
    render::RenderOptions green;
    green.background_top = green.background_bottom = glm::vec3(0.0f, 1.0f, 0.0f);
    struct Pose {
        const char* label;
        std::vector<std::pair<const char*, float>> channels;
    };
    const Pose poses[] = {
        {"rest", {}},
        {"AU 5 at E", {{"Left_Levator_Palpebrae", 1.0f}, {"Right_Levator_Palpebrae", 1.0f}}},
        {"eyes up", {{"Eyes_Up", 1.0f}}},
        {"eyes to the left", {{"Eyes_Left", 1.0f}}}};
    for (const Pose& pose : poses) {
        std::vector<float> activations(model.rig.channelCount(), 0.0f);
        for (const auto& [channel, value] : pose.channels)
            activations[*model.rig.channelIndex(channel)] = value;
        std::vector<glm::vec3> positions, normals;
        model.deform(activations, positions, normals);
        for (auto view : {render::ViewPreset::Front, render::ViewPreset::ThreeQuarter}) {
            auto camera = render::OrbitCamera::preset(view);
            camera.zoom(0.4f);  // the face fills the image
            const render::Image image = renderer.render(activations, camera, green, kSize, kSize);
            int backdrop = 0, pixels = 0;
            for (const char* side : {"left", "right"}) {
                // The box round the eye's corners and lids, drawn as the camera sees them.
                glm::ivec2 low(kSize), high(0);
                for (const char* part :
                     {"eye_inner_corner_", "eye_outer_corner_", "upper_eyelid_", "lower_eyelid_"}) {
                    const auto v =
                        static_cast<std::size_t>(model.rig.landmark(std::string(part) + side));
                    const glm::ivec2 at = project(camera, positions[v], kSize, kSize);
                    low = glm::min(low, at);
                    high = glm::max(high, at);
                }
                for (int y = std::max(0, low.y); y <= std::min(kSize - 1, high.y); ++y) {
                    for (int x = std::max(0, low.x); x <= std::min(kSize - 1, high.x); ++x) {
                        const auto* p = &image.rgba[(static_cast<std::size_t>(y) * kSize + x) * 4];
                        ++pixels;
                        if (p[1] > 200 && p[0] < 60 && p[2] < 60) ++backdrop;
                    }
                }
            }
            INFO(std::string(pose.label)
                 << ", view " << static_cast<int>(view) << ": " << backdrop << " of " << pixels
                 << " pixels round the eyes are backdrop");
            CHECK(pixels > 2000);
            CHECK(backdrop == 0);
        }
    }
}

TEST_CASE("ambient occlusion darkens the hollows, leaves the open face, and is off by default") {
    const auto& model = shippedFace();
    render::OffscreenRenderer renderer(model);
    constexpr int kSize = 480;
    const std::vector<float> neutral(model.rig.channelCount(), 0.0f);
    auto camera = render::OrbitCamera::preset(render::ViewPreset::Front);
    camera.zoom(0.5f);
    render::RenderOptions occluded;
    occluded.ambient_occlusion = true;
    const render::Image plain = renderer.render(neutral, camera, {}, kSize, kSize);
    const render::Image shaded = renderer.render(neutral, camera, occluded, kSize, kSize);
    // Turned off again, the picture is the plain one: the option is the only difference.
    CHECK(renderer.render(neutral, camera, {}, kSize, kSize).rgba == plain.rgba);
    const auto brightness = [&](const render::Image& image, const char* landmark) {
        return brightnessNear(image, model, camera, landmark);
    };
    // The lips' meeting line and the eyes' inner corners lie in the head's own shade (at 480
    // pixels: 20 and 6 grey levels darker); the open cheeks and the nose's tip do not.
    CHECK(brightness(shaded, "upper_inner_lip") < brightness(plain, "upper_inner_lip") - 10.0);
    for (const char* hollow : {"eye_inner_corner_left", "eye_inner_corner_right"}) {
        CAPTURE(hollow);
        CHECK(brightness(shaded, hollow) < brightness(plain, hollow) - 3.0);
    }
    for (const char* open : {"cheek_left", "cheek_right", "nose_tip"}) {
        CAPTURE(open);
        CHECK(std::abs(brightness(shaded, open) - brightness(plain, open)) < 1.5);
    }
}

TEST_CASE("the key light's shadows fall where the face hides the light, and are off by default") {
    const auto& model = shippedFace();
    render::OffscreenRenderer renderer(model);
    constexpr int kSize = 480;
    const std::vector<float> neutral(model.rig.channelCount(), 0.0f);
    // The portrait framing: the chin and the neck under it are in the picture.
    const auto camera = render::OrbitCamera::preset(render::ViewPreset::Front);
    render::RenderOptions shadowed;
    shadowed.key_shadows = true;
    const render::Image plain = renderer.render(neutral, camera, {}, kSize, kSize);
    const render::Image shaded = renderer.render(neutral, camera, shadowed, kSize, kSize);
    // Turned off again, the picture is the plain one: the shadow map leaves no state behind.
    CHECK(renderer.render(neutral, camera, {}, kSize, kSize).rgba == plain.rgba);
    const auto brightness = [&](const render::Image& image, const char* landmark, float down_cm,
                                float across_cm) {
        return brightnessNear(image, model, camera, landmark, down_cm, across_cm);
    };
    // The chin's shadow on the neck below it (at 480 pixels: 60 grey levels darker), the nose's
    // beside its wing on the side away from the light (25), and the brow's and lid's on the eye's
    // inner corner (29); the open cheeks, the nose's tip and the forehead face the light.
    CHECK(brightness(shaded, "chin", 1.5f, 0.0f) < brightness(plain, "chin", 1.5f, 0.0f) - 30.0);
    CHECK(brightness(shaded, "nose_wing_right", 0.3f, -0.2f) <
          brightness(plain, "nose_wing_right", 0.3f, -0.2f) - 12.0);
    CHECK(brightness(shaded, "eye_inner_corner_right", 0.0f, 0.0f) <
          brightness(plain, "eye_inner_corner_right", 0.0f, 0.0f) - 12.0);
    for (const char* open : {"cheek_left", "cheek_right", "nose_tip", "forehead"}) {
        CAPTURE(open);
        CHECK(std::abs(brightness(shaded, open, 0.0f, 0.0f) - brightness(plain, open, 0.0f, 0.0f)) <
              1.5);
    }
}

TEST_CASE("a shut eye's lashes hang over its lower lid, and an open eye shows none there") {
    const auto& model = shippedFace();
    render::OffscreenRenderer renderer(model);
    constexpr int kSize = 640;
    // Close up in front, so a millimetre is a few pixels.
    auto camera = render::OrbitCamera::preset(render::ViewPreset::Front);
    camera.distance /= 3.0f;
    // A wink: the left eye shut by its lid's orbicularis, the right one open.
    std::vector<float> wink(model.rig.channelCount(), 0.0f);
    const auto shut_channel = model.rig.channelIndex("Left_Orbicularis_Oculi");
    REQUIRE(shut_channel);
    wink[*shut_channel] = 1.0f;
    std::vector<glm::vec3> positions, normals;
    model.deform(wink, positions, normals);
    const auto at = [&](const char* landmark) {
        return positions[static_cast<std::size_t>(model.rig.landmark(landmark))];
    };
    // The shut eye's lids meet; the open one's keep their rest gap.
    REQUIRE(glm::distance(at("upper_eyelid_left"), at("lower_eyelid_left")) < 0.2f);
    REQUIRE(glm::distance(at("upper_eyelid_right"), at("lower_eyelid_right")) > 0.5f);
    const render::Image image = renderer.render(wink, camera, {}, kSize, kSize);
    // Just under each lower lid's margin, against the skin 4 mm lower: the shut eye's lashes are a
    // dark line there, the open eye's lower lid is skin.
    const double shut_lid = brightnessAt(image, camera, at("lower_eyelid_left"), 0.07f);
    const double shut_skin = brightnessAt(image, camera, at("lower_eyelid_left"), 0.4f);
    const double open_lid = brightnessAt(image, camera, at("lower_eyelid_right"), 0.07f);
    const double open_skin = brightnessAt(image, camera, at("lower_eyelid_right"), 0.4f);
    CAPTURE(shut_lid);
    CAPTURE(shut_skin);
    CAPTURE(open_lid);
    CAPTURE(open_skin);
    CHECK(shut_lid < shut_skin - 60.0);
    CHECK(open_lid > open_skin - 25.0);
}
