#include "facs/evaluate.hpp"

#include <algorithm>

namespace facsimile::facs {

Evaluation evaluate(const Expression& expression, const AuLibrary& library, const Blender* rules,
                    MixerKind mixer) {
    static const Blender kNoRules;
    Evaluation evaluation;
    evaluation.blend = (rules ? *rules : kNoRules).apply(expression, rules ? &library : nullptr);

    std::vector<Contribution> contributions;
    for (const AuActivation& unit : evaluation.blend.output.units) {
        if (evaluation.blend.isCombined(unit)) continue;
        const AuEntry* entry = library.find(unit.au);
        if (!entry) {
            evaluation.uncalibrated.push_back(formatToken(unit));
            continue;
        }
        contributions.push_back({formatToken(unit), entry->key, unit.intensity, unit.side,
                                 scaledActivations(entry->muscles, unit.intensity, unit.side)});
    }
    for (const CombinedUnit& combined : evaluation.blend.combinations) {
        const AuEntry* entry = library.find(combined.key);
        if (!entry) continue;  // the blender only combines calibrated keys
        contributions.push_back(
            {contributionLabel(combined.key, combined.intensity, combined.side), combined.key,
             combined.intensity, combined.side,
             scaledActivations(entry->muscles, combined.intensity, combined.side)});
    }
    // Columns in key order, so that a combination sits next to its parts' neighbours.
    std::stable_sort(contributions.begin(), contributions.end(),
                     [](const Contribution& a, const Contribution& b) { return a.key < b.key; });

    evaluation.contributions = mix(contributions, library.channels(), mixer);
    for (std::size_t row = 0; row < evaluation.contributions.channels.size(); ++row)
        evaluation.muscles[evaluation.contributions.channels[row]] =
            evaluation.contributions.mixed[row];
    return evaluation;
}

std::vector<float> toDense(const std::map<std::string, float>& muscles,
                           const ChannelSet& channels) {
    std::vector<float> values;
    values.reserve(channels.size());
    for (const ChannelRange& channel : channels.channels()) {
        const auto it = muscles.find(channel.name);
        values.push_back(it == muscles.end() ? 0.0f : it->second);
    }
    return values;
}

}  // namespace facsimile::facs
