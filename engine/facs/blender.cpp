#include "facs/blender.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "facs/json_support.hpp"
#include "facs/library.hpp"
#include "facs/mixer.hpp"

namespace facsimile::facs {

using detail::Json;

namespace {

constexpr std::array<RuleKind, 4> kKindOrder{RuleKind::Implication, RuleKind::Exclusive,
                                             RuleKind::Dominance, RuleKind::Combination};
constexpr std::array<Side, 2> kHalves{Side::Left, Side::Right};

// ---- per-side working state ----------------------------------------------------------------

/// One AU during blending: its intensity on each half of the face (absent = not active there).
struct Slot {
    std::array<std::optional<float>, 2> value;
    /// Index of the combination rule that took this AU on each half, or -1.
    std::array<int, 2> combination{-1, -1};
    /// Written as one two-sided token; recombined into one as long as both halves agree.
    bool joined{false};

    bool empty() const { return !value[0] && !value[1]; }
    bool recombines() const {
        return joined && value[0] && value[1] && *value[0] == *value[1] &&
               combination[0] == combination[1];
    }
};

using State = std::map<int, Slot>;

std::optional<float> valueOf(const State& state, int au, std::size_t half) {
    const auto it = state.find(au);
    return it == state.end() ? std::nullopt : it->second.value[half];
}

void setValue(State& state, int au, std::size_t half, std::optional<float> value) {
    Slot& slot = state[au];
    slot.value[half] = value;
    if (slot.empty()) state.erase(au);
}

State toState(const Expression& expression) {
    State state;
    for (const AuActivation& unit : expression.units) {
        Slot& slot = state[unit.au];
        for (std::size_t half = 0; half < 2; ++half) {
            if (unit.side != Side::Both && unit.side != kHalves[half]) continue;
            slot.value[half] = std::max(slot.value[half].value_or(unit.intensity), unit.intensity);
        }
        if (unit.side == Side::Both) slot.joined = true;
    }
    return state;
}

Expression toExpression(const State& state) {
    Expression expression;
    for (const auto& [au, slot] : state) {
        if (slot.recombines()) {
            expression.units.push_back({au, *slot.value[0], Side::Both});
            continue;
        }
        for (std::size_t half = 0; half < 2; ++half)
            if (slot.value[half])
                expression.units.push_back({au, *slot.value[half], kHalves[half]});
    }
    return expression;
}

std::vector<IntensityChange> diff(const State& before, const State& after) {
    std::set<int> aus;
    for (const auto& [au, slot] : before) aus.insert(au);
    for (const auto& [au, slot] : after) aus.insert(au);
    std::vector<IntensityChange> changes;
    for (int au : aus) {
        const auto b = before.find(au);
        const auto a = after.find(au);
        const Slot was = b == before.end() ? Slot{} : b->second;
        const Slot now = a == after.end() ? Slot{} : a->second;
        const bool left = was.value[0] != now.value[0];
        const bool right = was.value[1] != now.value[1];
        if (left && right && was.value[0] == was.value[1] && now.value[0] == now.value[1] &&
            (was.joined || now.joined)) {
            changes.push_back({au, Side::Both, was.value[0], now.value[0]});
            continue;
        }
        for (std::size_t half = 0; half < 2; ++half)
            if (was.value[half] != now.value[half])
                changes.push_back({au, kHalves[half], was.value[half], now.value[half]});
    }
    return changes;
}

// ---- rule semantics, one half of the face at a time -----------------------------------------

void applyImplication(const Rule& rule, State& state, std::size_t half, float epsilon) {
    const std::optional<float> trigger = valueOf(state, rule.trigger, half);
    if (!trigger || *trigger < rule.min_intensity || valueOf(state, rule.implied, half)) return;
    const float implied = std::min(1.0f, *trigger * rule.fraction);
    if (implied <= epsilon) return;
    const bool fresh = state.find(rule.implied) == state.end();
    setValue(state, rule.implied, half, implied);
    if (fresh) state[rule.implied].joined = state[rule.trigger].joined;
}

void applyExclusive(const Rule& rule, State& state, std::size_t half) {
    std::optional<int> winner;
    float best = 0.0f;
    for (int au : rule.alternatives) {
        const std::optional<float> value = valueOf(state, au, half);
        if (value && (!winner || *value > best)) {
            winner = au;
            best = *value;
        }
    }
    if (!winner) return;
    for (int au : rule.alternatives)
        if (au != *winner && valueOf(state, au, half)) setValue(state, au, half, std::nullopt);
}

void applyDominance(const Rule& rule, State& state, std::size_t half, float epsilon) {
    const std::optional<float> dominant = valueOf(state, rule.dominant, half);
    const std::optional<float> masked = valueOf(state, rule.masked, half);
    if (!dominant || !masked) return;
    const float attenuated = *masked * (1.0f - *dominant * rule.strength);
    if (attenuated == *masked) return;
    setValue(state, rule.masked, half,
             attenuated <= epsilon ? std::nullopt : std::optional<float>(attenuated));
}

/// Takes the parts of a combination on each half where all are present and still free. Returns
/// the combined units, merged into one two-sided unit when the parts stay two-sided tokens.
std::vector<CombinedUnit> applyCombination(const Rule& rule, int rule_index, State& state) {
    std::array<std::optional<float>, 2> taken;
    for (std::size_t half = 0; half < 2; ++half) {
        float weakest = 1.0f;
        bool complete = true;
        for (int part : rule.combination.parts()) {
            const auto it = state.find(part);
            if (it == state.end() || !it->second.value[half] ||
                it->second.combination[half] != -1) {
                complete = false;
                break;
            }
            weakest = std::min(weakest, *it->second.value[half]);
        }
        if (!complete) continue;
        for (int part : rule.combination.parts()) state[part].combination[half] = rule_index;
        taken[half] = weakest;
    }
    std::vector<CombinedUnit> units;
    const bool two_sided =
        taken[0] && taken[1] &&
        std::all_of(rule.combination.parts().begin(), rule.combination.parts().end(),
                    [&](int part) { return state[part].recombines(); });
    if (two_sided) {
        units.push_back({rule.combination, *taken[0], Side::Both});
        return units;
    }
    for (std::size_t half = 0; half < 2; ++half)
        if (taken[half]) units.push_back({rule.combination, *taken[half], kHalves[half]});
    return units;
}

// ---- trace text -------------------------------------------------------------------------------

std::string sidePrefix(Side side) {
    return side == Side::Left ? "L" : side == Side::Right ? "R" : "";
}

std::string describeChange(const IntensityChange& change) {
    std::string text = sidePrefix(change.side) + std::to_string(change.au) + ": ";
    if (!change.before) return text + "added at " + formatNumber(*change.after);
    return text + formatNumber(*change.before) + " -> " +
           (change.after ? formatNumber(*change.after) : "dropped");
}

std::string joinInts(const std::vector<int>& values, std::string_view separator) {
    std::string text;
    for (int value : values) {
        if (!text.empty()) text += separator;
        text += std::to_string(value);
    }
    return text;
}

// ---- validation -------------------------------------------------------------------------------

struct RuleProblem {
    std::string field;
    std::string reason;
};

std::string notACode(int au) {
    return "AU " + std::to_string(au) + " is not a FACS code";
}

std::optional<RuleProblem> checkRule(const Rule& rule) {
    if (rule.id.empty()) return RuleProblem{"id", "missing or empty"};
    if (rule.source.empty())
        return RuleProblem{"source", "missing or empty (every rule cites its source)"};
    if (rule.note.empty()) return RuleProblem{"note", "missing or empty"};
    switch (rule.kind) {
        case RuleKind::Dominance:
            if (!isFacsCode(rule.dominant)) return RuleProblem{"dominant", notACode(rule.dominant)};
            if (!isFacsCode(rule.masked)) return RuleProblem{"masked", notACode(rule.masked)};
            if (rule.dominant == rule.masked)
                return RuleProblem{"masked", "an AU cannot mask itself"};
            if (!(rule.strength > 0.0f && rule.strength <= 1.0f))
                return RuleProblem{"strength", formatNumber(rule.strength) + " is outside (0, 1]"};
            break;
        case RuleKind::Exclusive:
            if (rule.alternatives.size() < 2)
                return RuleProblem{"alternatives", "needs at least two AUs"};
            for (std::size_t i = 0; i < rule.alternatives.size(); ++i) {
                const int au = rule.alternatives[i];
                if (!isFacsCode(au)) return RuleProblem{"alternatives", notACode(au)};
                if (std::count(rule.alternatives.begin(), rule.alternatives.begin() + i, au) > 0)
                    return RuleProblem{"alternatives",
                                       "AU " + std::to_string(au) + " appears twice"};
            }
            break;
        case RuleKind::Implication:
            if (!isFacsCode(rule.trigger)) return RuleProblem{"trigger", notACode(rule.trigger)};
            if (!isFacsCode(rule.implied)) return RuleProblem{"implied", notACode(rule.implied)};
            if (rule.trigger == rule.implied)
                return RuleProblem{"implied", "an AU cannot imply itself"};
            if (!(rule.fraction > 0.0f && rule.fraction <= 1.0f))
                return RuleProblem{"fraction", formatNumber(rule.fraction) + " is outside (0, 1]"};
            if (!(rule.min_intensity >= 0.0f && rule.min_intensity <= 1.0f))
                return RuleProblem{"min_intensity",
                                   formatNumber(rule.min_intensity) + " is outside 0..1"};
            break;
        case RuleKind::Combination:
            if (!rule.combination.isCombination())
                return RuleProblem{"combination", "needs two or more AUs, e.g. \"1+2\""};
            break;
    }
    return std::nullopt;
}

/// Checks every rule and the uniqueness of ids; `prefix` starts each message (file name).
void checkRules(const std::vector<Rule>& rules, float epsilon, const std::string& prefix) {
    if (!(epsilon >= 0.0f && epsilon < 0.5f))
        throw RulesError(prefix + "epsilon: " + formatNumber(epsilon) + " is outside [0, 0.5)");
    for (std::size_t i = 0; i < rules.size(); ++i) {
        const std::string path = "rules[" + std::to_string(i) + "]";
        if (auto problem = checkRule(rules[i]))
            throw RulesError(prefix + path + "." + problem->field + ": " + problem->reason);
        for (std::size_t j = 0; j < i; ++j)
            if (rules[j].id == rules[i].id)
                throw RulesError(prefix + path + ".id: " + detail::jsonQuoted(rules[i].id) +
                                 " is already the id of rules[" + std::to_string(j) + "]");
    }
}

// ---- file reading -----------------------------------------------------------------------------

std::optional<RuleKind> parseKind(std::string_view text) {
    for (RuleKind kind : kKindOrder)
        if (ruleKindName(kind) == text) return kind;
    return std::nullopt;
}

class RuleReader {
  public:
    RuleReader(const Json& object, std::string origin, std::string path)
        : object_(object), origin_(std::move(origin)), path_(std::move(path)) {}

    RulesError error(std::string_view field, const std::string& what) const {
        return RulesError(origin_ + ": " + detail::fieldPath(path_, field) + ": " + what);
    }

    const Json* find(std::string_view field) const {
        const auto it = object_.find(std::string(field));
        return it == object_.end() ? nullptr : &*it;
    }

    const Json& require(std::string_view field) const {
        const Json* value = find(field);
        if (!value) throw error(field, "missing");
        return *value;
    }

    std::string text(std::string_view field) const {
        const Json& value = require(field);
        if (!value.is_string())
            throw error(field, "expected a string, got " + detail::describeValue(value));
        return value.get<std::string>();
    }

    int au(const Json& value, std::string_view field) const {
        if (!value.is_number_integer())
            throw error(field, "expected an AU number, got " + detail::describeValue(value));
        const auto number = value.get<long long>();
        if (!isFacsCode(static_cast<int>(std::clamp(number, -1LL, 1000LL))))
            throw error(field, "AU " + value.dump() + " is not a FACS code");
        return static_cast<int>(number);
    }

    int au(std::string_view field) const { return au(require(field), field); }

    float number(std::string_view field, float fallback) const {
        const Json* value = find(field);
        if (!value) return fallback;
        if (!value->is_number())
            throw error(field, "expected a number, got " + detail::describeValue(*value));
        const double number = value->get<double>();
        // Beyond a float's range the conversion would be undefined behaviour.
        if (!std::isfinite(number) ||
            std::abs(number) > static_cast<double>(std::numeric_limits<float>::max()))
            throw error(field, value->dump() + " is not a finite number");
        return static_cast<float>(number);
    }

  private:
    const Json& object_;
    std::string origin_;
    std::string path_;
};

Rule readRule(const Json& object, const std::string& origin, const std::string& path) {
    if (!object.is_object())
        throw RulesError(origin + ": " + detail::typeMessage(path, "an object", object));
    const RuleReader reader(object, origin, path);
    Rule rule;
    rule.id = reader.text("id");
    const std::string kind = reader.text("kind");
    const std::optional<RuleKind> parsed_kind = parseKind(kind);
    if (!parsed_kind)
        throw reader.error("kind",
                           detail::jsonQuoted(kind) +
                               " is not one of implication, exclusive, dominance, combination");
    rule.kind = *parsed_kind;
    rule.source = reader.text("source");
    rule.note = reader.text("note");
    const Json& confirmed = reader.require("confirmed");
    if (!confirmed.is_boolean())
        throw reader.error("confirmed",
                           "expected true or false, got " + detail::describeValue(confirmed));
    rule.confirmed = confirmed.get<bool>();

    switch (rule.kind) {
        case RuleKind::Dominance:
            detail::checkFields<RulesError>(
                object, origin, path,
                {"id", "kind", "source", "note", "confirmed", "dominant", "masked", "strength"});
            rule.dominant = reader.au("dominant");
            rule.masked = reader.au("masked");
            rule.strength = reader.number("strength", 1.0f);
            break;
        case RuleKind::Exclusive: {
            detail::checkFields<RulesError>(
                object, origin, path,
                {"id", "kind", "source", "note", "confirmed", "alternatives"});
            const Json& list = reader.require("alternatives");
            if (!list.is_array())
                throw reader.error("alternatives", "expected an array of AU numbers, got " +
                                                       detail::describeValue(list));
            for (const Json& item : list)
                rule.alternatives.push_back(reader.au(item, "alternatives"));
            break;
        }
        case RuleKind::Implication:
            detail::checkFields<RulesError>(object, origin, path,
                                            {"id", "kind", "source", "note", "confirmed", "trigger",
                                             "implied", "fraction", "min_intensity"});
            rule.trigger = reader.au("trigger");
            rule.implied = reader.au("implied");
            rule.fraction = reader.number("fraction", 1.0f);
            rule.min_intensity = reader.number("min_intensity", 0.0f);
            break;
        case RuleKind::Combination: {
            detail::checkFields<RulesError>(
                object, origin, path, {"id", "kind", "source", "note", "confirmed", "combination"});
            const std::string key = reader.text("combination");
            std::string reason;
            const std::optional<AuKey> parsed = AuKey::parse(key, &reason);
            if (!parsed) throw reader.error("combination", reason);
            rule.combination = *parsed;
            break;
        }
    }
    return rule;
}

}  // namespace

// ---- public -----------------------------------------------------------------------------------

std::string_view ruleKindName(RuleKind kind) {
    switch (kind) {
        case RuleKind::Implication:
            return "implication";
        case RuleKind::Exclusive:
            return "exclusive";
        case RuleKind::Dominance:
            return "dominance";
        case RuleKind::Combination:
            return "combination";
    }
    return "dominance";
}

std::vector<int> Rule::aus() const {
    switch (kind) {
        case RuleKind::Dominance:
            return {dominant, masked};
        case RuleKind::Exclusive:
            return alternatives;
        case RuleKind::Implication:
            return {trigger, implied};
        case RuleKind::Combination:
            return combination.parts();
    }
    return {};
}

std::string Rule::describe() const {
    switch (kind) {
        case RuleKind::Dominance:
            return std::to_string(dominant) + " masks " + std::to_string(masked) +
                   (strength != 1.0f ? " (strength " + formatNumber(strength) + ")" : "");
        case RuleKind::Exclusive:
            return joinInts(alternatives, "@");
        case RuleKind::Implication: {
            std::string text = std::to_string(trigger) + " brings " + std::to_string(implied);
            if (fraction != 1.0f) text += " at x" + formatNumber(fraction);
            if (min_intensity > 0.0f) text += " from " + formatNumber(min_intensity);
            return text;
        }
        case RuleKind::Combination:
            return combination.toString() + " combined";
    }
    return id;
}

bool BlendResult::isCombined(const AuActivation& unit) const {
    const auto covered = [&](Side half) {
        for (const CombinedUnit& combined : combinations) {
            const auto& parts = combined.key.parts();
            if ((combined.side == Side::Both || combined.side == half) &&
                std::find(parts.begin(), parts.end(), unit.au) != parts.end())
                return true;
        }
        return false;
    };
    if (unit.side == Side::Both) return covered(Side::Left) && covered(Side::Right);
    return covered(unit.side);
}

Blender::Blender(std::vector<Rule> rules, float epsilon)
    : rules_(std::move(rules)), epsilon_(epsilon) {
    checkRules(rules_, epsilon_, "");
}

Blender Blender::load(const std::filesystem::path& path) {
    return parse(detail::readTextFile<RulesError>(path), path.string());
}

Blender Blender::parse(std::string_view json_text, const std::string& origin) {
    const Json root = detail::parseJson<RulesError>(json_text, origin);
    detail::checkHeader<RulesError>(root, origin, kFormat, kVersion);
    detail::checkFields<RulesError>(root, origin, "",
                                    {"format", "version", "note", "epsilon", "rules"});
    float epsilon = kDefaultEpsilon;
    if (const auto it = root.find("epsilon"); it != root.end()) {
        if (!it->is_number())
            throw RulesError(origin + ": " + detail::typeMessage("epsilon", "a number", *it));
        epsilon = static_cast<float>(it->get<double>());
    }
    const auto list = root.find("rules");
    if (list == root.end()) throw RulesError(origin + ": rules: missing");
    if (!list->is_array())
        throw RulesError(origin + ": " + detail::typeMessage("rules", "an array", *list));
    std::vector<Rule> rules;
    for (std::size_t i = 0; i < list->size(); ++i)
        rules.push_back(readRule((*list)[i], origin, "rules[" + std::to_string(i) + "]"));
    checkRules(rules, epsilon, origin + ": ");
    return Blender(std::move(rules), epsilon);
}

const Rule* Blender::find(std::string_view id) const {
    for (const Rule& rule : rules_)
        if (rule.id == id) return &rule;
    return nullptr;
}

BlendResult Blender::apply(const Expression& input, const AuLibrary* library) const {
    BlendResult result;
    result.input = input;
    State state = toState(input);

    const auto fired = [&](const Rule& rule) {
        RuleFiring firing;
        firing.rule_id = rule.id;
        firing.kind = rule.kind;
        firing.aus = rule.aus();
        firing.source = rule.source;
        firing.confirmed = rule.confirmed;
        return firing;
    };

    for (RuleKind kind : kKindOrder) {
        if (kind == RuleKind::Combination) continue;
        for (const Rule& rule : rules_) {
            if (rule.kind != kind) continue;
            const State before = state;
            for (std::size_t half = 0; half < 2; ++half) {
                if (kind == RuleKind::Implication) applyImplication(rule, state, half, epsilon_);
                if (kind == RuleKind::Exclusive) applyExclusive(rule, state, half);
                if (kind == RuleKind::Dominance) applyDominance(rule, state, half, epsilon_);
            }
            std::vector<IntensityChange> changes = diff(before, state);
            if (changes.empty()) continue;
            RuleFiring firing = fired(rule);
            firing.summary = rule.describe() + ":";
            for (std::size_t i = 0; i < changes.size(); ++i)
                firing.summary += (i == 0 ? " " : ", ") + describeChange(changes[i]);
            firing.changes = std::move(changes);
            result.trace.push_back(std::move(firing));
        }
    }

    if (library) {
        // Largest combinations first, so that 1+2+4 wins over 1+2 when all three are present.
        std::vector<std::size_t> order;
        for (std::size_t i = 0; i < rules_.size(); ++i)
            if (rules_[i].kind == RuleKind::Combination && library->contains(rules_[i].combination))
                order.push_back(i);
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            return rules_[a].combination.parts().size() > rules_[b].combination.parts().size();
        });
        for (std::size_t index : order) {
            const Rule& rule = rules_[index];
            std::vector<CombinedUnit> units =
                applyCombination(rule, static_cast<int>(index), state);
            if (units.empty()) continue;
            RuleFiring firing = fired(rule);
            firing.summary = rule.describe() + ": the mixer uses";
            for (std::size_t i = 0; i < units.size(); ++i)
                firing.summary +=
                    (i == 0 ? " " : ", ") +
                    contributionLabel(units[i].key, units[i].intensity, units[i].side);
            firing.summary += " in place of " + joinInts(rule.combination.parts(), ", ");
            firing.combined = units;
            result.combinations.insert(result.combinations.end(), units.begin(), units.end());
            result.trace.push_back(std::move(firing));
        }
    }

    result.output = toExpression(state);
    return result;
}

}  // namespace facsimile::facs
