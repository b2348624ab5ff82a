// The face viewport with a real (offscreen) OpenGL context: it draws the face only when what it
// shows changes, quickly (smaller, no multisampling) while it moves, and full size and
// multisampled once it holds still.

#include <doctest/doctest.h>

#include <cstdlib>

#include "render/gl_context.hpp"
#include "render/image_io.hpp"
#include "ui/imgui_harness.hpp"
#include "ui/panel_viewport.hpp"
#include "ui/shipped_face.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;

namespace {

struct Difference {
    double mean = 0.0;  ///< mean absolute difference per channel, in 0..255 levels
    int largest = 0;
};

// Compares `small` with `large` sampled at the same place (nearest pixel): the quick drawing is
// smaller than the viewport and stretched to fill it.
Difference compare(const render::Image& small, const render::Image& large) {
    REQUIRE(small.width > 0);
    REQUIRE(small.height > 0);
    Difference d;
    double sum = 0.0;
    for (int y = 0; y < small.height; ++y) {
        for (int x = 0; x < small.width; ++x) {
            const int lx = (2 * x + 1) * large.width / (2 * small.width);
            const int ly = (2 * y + 1) * large.height / (2 * small.height);
            for (int c = 0; c < 3; ++c) {
                const int a = small.rgba[(static_cast<std::size_t>(y) * small.width + x) * 4 + c];
                const int b = large.rgba[(static_cast<std::size_t>(ly) * large.width + lx) * 4 + c];
                sum += std::abs(a - b);
                d.largest = std::max(d.largest, std::abs(a - b));
            }
        }
    }
    d.mean = sum / (3.0 * small.width * small.height);
    return d;
}

}  // namespace

TEST_CASE("the viewport draws a moving face quickly and a still one multisampled, once each") {
    render::OffscreenContext context;
    ui::SuiteState state(test::shippedFace(), facs::ShippedData::load());
    test::ImGuiHarness ui(ImVec2(480, 400));
    ui::ViewportPanel viewport;
    auto frame = [&] { ui.frame([&] { viewport.draw(state); }); };

    frame();  // the first frame is drawn quickly, the next (nothing changed) multisampled
    CHECK(viewport.faceDraws() == 1);
    CHECK(viewport.quickFaceDraws() == 1);
    const render::Image quick = viewport.shownFrame();
    frame();
    CHECK(viewport.faceDraws() == 2);
    CHECK(viewport.quickFaceDraws() == 1);
    const render::Image settled = viewport.shownFrame();
    REQUIRE(settled.width > 100);
    // Three quarters of the size, and the same face: only the edges differ.
    CHECK(quick.width == settled.width * 3 / 4);
    CHECK(quick.height == settled.height * 3 / 4);
    const Difference first = compare(quick, settled);
    CHECK(first.mean < 3.0);
    CHECK(first.largest > 40);

    for (int i = 0; i < 5; ++i) frame();  // still: nothing drawn
    CHECK(viewport.faceDraws() == 2);

    // A face that changes every frame is drawn quickly every frame ...
    const auto jaw = *state.model.rig.channelIndex("Jaw");
    for (int i = 1; i <= 6; ++i) {
        state.activations[jaw] = 0.1f * static_cast<float>(i);
        ++state.pose_version;
        frame();
    }
    CHECK(viewport.faceDraws() == 8);
    CHECK(viewport.quickFaceDraws() == 7);
    const render::Image moving = viewport.shownFrame();
    // ... and multisampled once when it stops, then not again.
    for (int i = 0; i < 4; ++i) frame();
    CHECK(viewport.faceDraws() == 9);
    CHECK(viewport.quickFaceDraws() == 7);
    const render::Image at_rest = viewport.shownFrame();
    const Difference last = compare(moving, at_rest);
    CHECK(last.mean < 3.0);
    CHECK(compare(quick, at_rest).mean > last.mean);  // the jaw did move

    // The camera counts as a change too.
    state.camera.orbit(10.0f, 0.0f);
    frame();
    CHECK(viewport.quickFaceDraws() == 8);
    CHECK(viewport.faceDraws() == 10);
    // A capture of the face caught moving is the full drawing, made then; the next frame, at
    // rest, has nothing left to draw.
    const render::Image captured = viewport.lastFrame();
    CHECK(captured.width == settled.width);
    CHECK(captured.height == settled.height);
    CHECK(viewport.faceDraws() == 11);
    CHECK(compare(viewport.shownFrame(), captured).mean == 0.0);
    frame();
    CHECK(viewport.faceDraws() == 11);
}

TEST_CASE("frames recorded to PNG are always the multisampled drawing") {
    render::OffscreenContext context;
    ui::SuiteState state(test::shippedFace(), facs::ShippedData::load());
    test::ImGuiHarness ui(ImVec2(320, 280));
    ui::ViewportPanel viewport;
    const auto folder = std::filesystem::temp_directory_path() /
                        ("facsimile-viewport-" + std::to_string(std::rand()));
    viewport.startRecording(folder);
    const auto jaw = *state.model.rig.channelIndex("Jaw");
    for (int i = 1; i <= 3; ++i) {
        state.activations[jaw] = 0.2f * static_cast<float>(i);
        ++state.pose_version;
        ui.frame([&] { viewport.draw(state); });
    }
    CHECK(viewport.stopRecording() == 3);
    CHECK(viewport.faceDraws() == 3);
    CHECK(viewport.quickFaceDraws() == 0);
    CHECK(std::filesystem::exists(folder / "frame_00003.png"));
    std::filesystem::remove_all(folder);
}
