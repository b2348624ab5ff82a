// `facsimile mix EXPR`: the muscle vector an expression produces through the library, the
// blender and a mixer, with the per-AU contributions (the paper's Tables 2 and 3).

#include <cmath>
#include <cstdio>
#include <memory>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facs_session.hpp"

namespace facsimile::app {
namespace {

struct MixArguments {
    std::string expression;
    std::string library;
    std::string mixer = "average";
    bool no_rules = false;
    bool json = false;
    bool all = false;
};

// JSON numbers to 4 decimals, so 1.4f prints as 1.4 and not 1.399999976158142.
double rounded(float value) { return std::round(static_cast<double>(value) * 1e4) / 1e4; }

void runMix(const MixArguments& args) {
    facs::MixerKind mixer = parseMixerOption(args.mixer);
    FacsSession session = FacsSession::load(args.library);
    facs::Expression input = session.resolve(args.expression);
    facs::Evaluation result = session.evaluate(input, !args.no_rules, mixer);
    const auto& table = result.contributions;
    if (args.json) {
        nlohmann::json out;
        out["input"] = facs::formatFacs(input);
        out["blended"] = facs::formatFacs(result.blend.output);
        out["mixer"] = std::string(facs::mixerName(mixer));
        out["rules"] = !args.no_rules;
        out["uncalibrated"] = result.uncalibrated;
        out["muscles"] = nlohmann::json::object();
        for (const auto& [name, value] : result.muscles) out["muscles"][name] = rounded(value);
        out["contributions"] = nlohmann::json::object();
        for (std::size_t r = 0; r < table.channels.size(); ++r) {
            if (table.active[r] == 0) continue;
            nlohmann::json row;
            for (std::size_t c = 0; c < table.labels.size(); ++c) row[table.labels[c]] = rounded(table.values[r][c]);
            out["contributions"][table.channels[r]] = row;
        }
        std::printf("%s\n", out.dump(2).c_str());
        return;
    }
    std::printf("input:   %s\nblended: %s%s\nmixer:   %s\n", facs::formatFacs(input).c_str(),
                facs::formatFacs(result.blend.output).c_str(), args.no_rules ? " (rules off)" : "",
                std::string(facs::mixerName(mixer)).c_str());
    if (!result.uncalibrated.empty()) {
        std::printf("not calibrated in the library (contribute nothing):");
        for (const auto& au : result.uncalibrated) std::printf(" %s", au.c_str());
        std::printf("\n");
    }
    std::printf("\n%-30s", "muscle");
    for (const auto& label : table.labels) std::printf(" %8s", label.c_str());
    std::printf(" %9s\n", mixer == facs::MixerKind::Average ? "average" : "maximum");
    for (std::size_t r = 0; r < table.channels.size(); ++r) {
        if (table.active[r] == 0 && !args.all) continue;
        std::printf("%-30s", table.channels[r].c_str());
        for (std::size_t c = 0; c < table.labels.size(); ++c) {
            std::printf(" %8.2f", static_cast<double>(table.values[r][c]));
        }
        std::printf(" %9.3f\n", static_cast<double>(table.mixed[r]));
    }
}

}  // namespace

void addMixCommand(CLI::App& app) {
    auto args = std::make_shared<MixArguments>();
    auto* command = app.add_subcommand("mix", "Print the muscle vector an expression produces (blender, then mixer)");
    command->add_option("EXPR", args->expression, "an expression name or AUs in any text form")->required();
    command->add_option("--library", args->library, "AU library (default: data/au_library.json)");
    command->add_option("--mixer", args->mixer, "average or maximum")->capture_default_str();
    command->add_flag("--no-rules", args->no_rules, "skip the co-occurrence rules");
    command->add_flag("--json", args->json, "print JSON with a \"muscles\" object holding every channel");
    command->add_flag("--all", args->all, "list every channel, not only the active ones");
    command->callback([args] { runMix(*args); });
}

}  // namespace facsimile::app
