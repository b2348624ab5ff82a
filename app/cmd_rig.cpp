// `facsimile rig`: the rig's channels, one a line, with kind and range; with -v, what each moves
// and where each of its points landed on the mesh (and from which landmark).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "face/face_model.hpp"

namespace facsimile::app {
namespace {

void printPoint(const face::Channel& c, const std::string& field, const glm::vec3& p) {
    std::printf("    %-10s (%6.2f, %6.2f, %6.2f) cm", field.c_str(), static_cast<double>(p.x),
                static_cast<double>(p.y), static_cast<double>(p.z));
    if (auto it = c.attachments.find(field); it != c.attachments.end()) {
        const glm::vec3& o = it->second.offset;
        std::printf("  = %s %+.2f %+.2f %+.2f", it->second.landmark.c_str(),
                    static_cast<double>(o.x), static_cast<double>(o.y), static_cast<double>(o.z));
    }
    std::printf("\n");
}

void printPlacement(const face::Channel& c) {
    switch (c.kind) {
        case face::ChannelKind::Linear:
            printPoint(c, "tail", c.linear.tail);
            printPoint(c, "head", c.linear.head);
            break;
        case face::ChannelKind::Sphincter:
            printPoint(c, "centre", c.sphincter.centre);
            if (c.sphincter.curved_slit) {
                printPoint(c, "slit_start", c.sphincter.slit_start);
                printPoint(c, "slit_end", c.sphincter.slit_end);
            }
            break;
        case face::ChannelKind::Sheet:
            printPoint(c, "origin", c.sheet.origin);
            printPoint(c, "edge", c.sheet.edge);
            break;
        case face::ChannelKind::Jaw:
            printPoint(c, "pivot", c.jaw.pivot);
            break;
        case face::ChannelKind::Head:
        case face::ChannelKind::Eyes: {
            const bool forward = c.motion.axis == face::RigidMotion::Axis::Forward;
            std::printf("    %s %+g %s at activation 1 (%s)\n",
                        std::string(face::axisName(c.motion.axis)).c_str(),
                        static_cast<double>(c.motion.amount), forward ? "cm" : "degrees",
                        c.kind == face::ChannelKind::Eyes
                            ? "both eyeballs about their centres; the lids follow the pitch"
                            : "the head on the neck: head joint and neck joint share it");
            break;
        }
    }
}

}  // namespace

void addRigCommand(CLI::App& app) {
    auto* command =
        app.add_subcommand("rig", "List the rig's channels: name, kind, range and what each moves");
    auto rig_path = std::make_shared<std::string>();
    auto verbose = std::make_shared<bool>(false);
    command->add_option("--rig", *rig_path, "rig file (default: the shipped data/face/rig.json)");
    command->add_flag(
        "-v,--verbose", *verbose,
        "also print each channel's description and where its points landed on the mesh");
    command->callback([rig_path, verbose] {
        face::FaceModel model =
            rig_path->empty() ? face::FaceModel::loadDefault() : face::FaceModel::load(*rig_path);
        if (*verbose) {
            std::printf("mesh %s, %zu vertices; landmarks from %s, scale %.3f\n",
                        model.rig.meshFile().c_str(), model.mesh.vertexCount(),
                        model.rig.landmarkFile().empty() ? "the rig file"
                                                         : model.rig.landmarkFile().c_str(),
                        static_cast<double>(model.rig.placementScale()));
        }
        for (const auto& c : model.rig.channels()) {
            std::printf("%-30s %-9s %g..%g", c.name.c_str(),
                        std::string(face::kindName(c.kind)).c_str(),
                        static_cast<double>(c.min_value), static_cast<double>(c.max_value));
            if (*verbose) std::printf("  %s", c.description.c_str());
            std::printf("\n");
            if (*verbose) printPlacement(c);
        }
    });
}

}  // namespace facsimile::app
