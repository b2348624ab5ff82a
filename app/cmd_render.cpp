// `facsimile render`: a face to PNG with no window, and no display needed.

#include <cstdio>
#include <memory>

#include <CLI/CLI.hpp>

#include "arguments.hpp"
#include "commands.hpp"
#include "face/face_model.hpp"
#include "render/offscreen_renderer.hpp"

namespace facsimile::app {
namespace {

struct RenderArguments {
    std::string muscles;
    std::string output;
    std::string size = "1024x768";
    std::string view = "front";
    std::string heat;
    bool wireframe = false;
    bool overlay = false;
};

void runRender(const RenderArguments& args) {
    if (args.output.empty()) throw CommandError("render: say where to write the image with -o FILE.png");
    ImageSize size = parseImageSize(args.size);
    auto view = render::parseViewPreset(args.view);
    if (!view) throw CommandError("--view '" + args.view + "': expected front, three-quarter, left or right");
    face::FaceModel model = face::FaceModel::loadDefault();
    std::vector<float> activations = face::activationsByName(model.rig, parseMuscleList(args.muscles));
    render::RenderOptions options;
    options.wireframe = args.wireframe;
    options.muscle_overlay = args.overlay;
    if (!args.heat.empty()) {
        auto index = model.rig.channelIndex(args.heat);
        if (!index) throw CommandError("--heat: there is no channel named '" + args.heat + "'");
        options.heat_map = true;
        options.selected_channel = static_cast<int>(*index);
    }
    render::OffscreenRenderer renderer(model);
    render::Image image =
        renderer.render(activations, render::OrbitCamera::preset(*view), options, size.width, size.height);
    render::writePng(args.output, image);
    std::printf("wrote %s (%dx%d)\n", args.output.c_str(), image.width, image.height);
}

}  // namespace

void addRenderCommand(CLI::App& app) {
    auto args = std::make_shared<RenderArguments>();
    auto* command = app.add_subcommand("render", "Render the face to a PNG without a window (works with no display)");
    command->add_option("--muscles", args->muscles,
                        "channel activations, e.g. 'Left_Zygomatic_Major=1.2,Right_Zygomatic_Major=1.2,Jaw=0.4' "
                        "(channels not named are 0; see `facsimile rig`)");
    command->add_option("-o,--output", args->output, "PNG file to write")->required();
    command->add_option("--size", args->size, "image size WIDTHxHEIGHT")->capture_default_str();
    command->add_option("--view", args->view, "front, three-quarter, left or right")->capture_default_str();
    command->add_flag("--wireframe", args->wireframe, "draw the mesh edges over the face");
    command->add_flag("--overlay", args->overlay, "draw the muscles: lines, ellipses, sheets and the jaw pivot");
    command->add_option("--heat", args->heat, "tint the face by one channel's influence");
    command->callback([args] { runRender(*args); });
}

}  // namespace facsimile::app
