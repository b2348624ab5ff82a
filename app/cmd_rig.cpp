// `facsimile rig`: the rig's channels, one a line, with kind and range.

#include <cstdio>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "face/face_model.hpp"

namespace facsimile::app {

void addRigCommand(CLI::App& app) {
    auto* command = app.add_subcommand("rig", "List the rig's channels: name, kind, range and what each moves");
    auto rig_path = std::make_shared<std::string>();
    auto verbose = std::make_shared<bool>(false);
    command->add_option("--rig", *rig_path, "rig file (default: the shipped data/face/rig.json)");
    command->add_flag("-v,--verbose", *verbose, "also print each channel's description");
    command->callback([rig_path, verbose] {
        face::FaceModel model = rig_path->empty() ? face::FaceModel::loadDefault() : face::FaceModel::load(*rig_path);
        for (const auto& c : model.rig.channels()) {
            std::printf("%-30s %-9s %g..%g", c.name.c_str(), std::string(face::kindName(c.kind)).c_str(),
                        static_cast<double>(c.min_value), static_cast<double>(c.max_value));
            if (*verbose) std::printf("  %s", c.description.c_str());
            std::printf("\n");
        }
    });
}

}  // namespace facsimile::app
