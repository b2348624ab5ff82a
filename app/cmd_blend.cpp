// `facsimile blend EXPR`: the co-occurrence rules applied to an expression, with a trace.

#include <cstdio>
#include <memory>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facs/blender.hpp"
#include "facs/shipped_data.hpp"
#include "facs_session.hpp"

namespace facsimile::app {
namespace {

struct BlendArguments {
    std::string expression;
    std::string rules;
    bool json = false;
};

nlohmann::json changeJson(const facs::IntensityChange& change) {
    nlohmann::json j{{"au", change.au}, {"side", std::string(facs::sideName(change.side))}};
    j["before"] = change.before ? nlohmann::json(*change.before) : nlohmann::json(nullptr);
    j["after"] = change.after ? nlohmann::json(*change.after) : nlohmann::json(nullptr);
    return j;
}

void runBlend(const BlendArguments& args) {
    facs::ExpressionSet expressions = facs::ExpressionSet::load(facs::defaultExpressionsPath());
    facs::Blender rules = facs::Blender::load(args.rules.empty() ? facs::defaultRulesPath() : std::filesystem::path(args.rules));
    facs::Expression input = resolveExpression(expressions, args.expression);
    facs::BlendResult result = rules.apply(input);
    if (args.json) {
        nlohmann::json out;
        out["input"] = facs::formatFacs(result.input);
        out["output"] = facs::formatFacs(result.output);
        out["rules_fired"] = nlohmann::json::array();
        for (const auto& firing : result.trace) {
            nlohmann::json f{{"rule", firing.rule_id},
                             {"kind", std::string(facs::ruleKindName(firing.kind))},
                             {"aus", firing.aus},
                             {"source", firing.source},
                             {"confirmed", firing.confirmed},
                             {"summary", firing.summary},
                             {"changes", nlohmann::json::array()}};
            for (const auto& change : firing.changes) f["changes"].push_back(changeJson(change));
            out["rules_fired"].push_back(f);
        }
        std::printf("%s\n", out.dump(2).c_str());
        return;
    }
    std::printf("input:  %s\n", facs::formatFacs(result.input).c_str());
    if (result.trace.empty()) std::printf("rules:  none fired\n");
    for (const auto& firing : result.trace) {
        std::printf("rule:   %-22s %s\n        source: %s%s\n", firing.rule_id.c_str(), firing.summary.c_str(),
                    firing.source.c_str(), firing.confirmed ? "" : " (unconfirmed)");
    }
    std::printf("output: %s\n", facs::formatFacs(result.output).c_str());
}

}  // namespace

void addBlendCommand(CLI::App& app) {
    auto args = std::make_shared<BlendArguments>();
    auto* command = app.add_subcommand("blend", "Apply the co-occurrence rules to an expression and show every rule that fired");
    command->add_option("EXPR", args->expression,
                        "an expression name (see data/expressions.json) or AUs: '{1,6,12,14}', '1+2+5B+26', 'L12:0.7'")
        ->required();
    command->add_option("--rules", args->rules, "rules file (default: data/facs/cooccurrence.json)");
    command->add_flag("--json", args->json, "print JSON: input, rules_fired (with changes), output");
    command->callback([args] { runBlend(*args); });
}

}  // namespace facsimile::app
