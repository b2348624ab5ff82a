#pragma once
// The AU blender (paper section 4.3.3): refines an AU set with FACS co-occurrence rules before
// mixing. Rules are data (data/facs/cooccurrence.json); each carries its source and whether
// the research could confirm it. Rules act on intensities, after Wojdel & Rothkrantz's fuzzy
// reading of FACS, not on bare AU sets. Rule kinds:
//
//  - implication  {trigger, implied, fraction, min_intensity}: a trigger at intensity t >=
//                 min_intensity brings the implied AU at t * fraction, only where it is absent.
//  - exclusive    {alternatives: [X, Y, ...]}: FACS's X@Y, "score X or Y, not both": the
//                 strongest survives, ties go to the one listed first.
//  - dominance    {dominant, masked, strength}: fuzzy masking, m' = m * (1 - d * strength);
//                 the masked AU is dropped when m' <= epsilon.
//  - combination  {combination: "1+2"}: a non-additive combination. When every part is present
//                 and the AU library calibrates the combination, the mixer uses that entry, at the
//                 smallest of the parts' intensities, in place of the parts. The parts stay in the
//                 refined AU set: in FACS both AUs are still scored.
//
// Kinds run in that order (complete the set, resolve alternatives, mask, then pick combined
// appearances); rules of one kind run in file order, each once, each seeing the result of the
// ones before. Combinations run largest first, and an AU serves one combination at most.
//
// Sides: every rule acts on the left and the right half of the face separately. 12 covers both
// halves, L12 only the left; so R15 does not exclude L12. In the result an AU given for both
// sides stays one token (12) as long as both halves agree, and splits into L/R tokens otherwise.
// Two activations of one AU on one side (possible only in a hand-built Expression) merge to the
// larger.
//
// A Blender is immutable after construction; apply() may be called from several threads.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facs/au_key.hpp"
#include "facs/errors.hpp"
#include "facs/notation.hpp"

namespace facsimile::facs {

class AuLibrary;

enum class RuleKind { Implication, Exclusive, Dominance, Combination };

std::string_view ruleKindName(RuleKind kind);

/// One co-occurrence rule. Only the fields of its kind are meaningful.
struct Rule {
    std::string id;
    RuleKind kind{RuleKind::Dominance};
    std::string source;     ///< citation, e.g. "FACS 2002 Manual, Reference Sections"
    std::string note;       ///< why the rule exists and how sure we are
    bool confirmed{false};  ///< false where the research could not confirm the FACS text

    int dominant{0};       ///< dominance
    int masked{0};         ///< dominance
    float strength{1.0f};  ///< dominance, in (0, 1]

    std::vector<int> alternatives;  ///< exclusive: two or more, in order of preference on ties

    int trigger{0};             ///< implication
    int implied{0};             ///< implication
    float fraction{1.0f};       ///< implication, in (0, 1]
    float min_intensity{0.0f};  ///< implication, in [0, 1]

    AuKey combination;  ///< combination: two or more parts

    /// The AUs the rule concerns, in the order written.
    std::vector<int> aus() const;
    /// One line: "9 masks 10", "51@52", "16 brings 25 (x1 from 0.6)", "1+2 combined".
    std::string describe() const;
};

/// One AU's intensity on one side before and after a rule. `before` is empty for an AU the rule
/// added, `after` for one it dropped. Side::Both when both halves changed alike.
struct IntensityChange {
    int au{0};
    Side side{Side::Both};
    std::optional<float> before;
    std::optional<float> after;

    friend bool operator==(const IntensityChange&, const IntensityChange&) = default;
};

/// A calibrated combination the mixer uses in place of its parts on `side`.
struct CombinedUnit {
    AuKey key;
    float intensity{1.0f};
    Side side{Side::Both};

    friend bool operator==(const CombinedUnit&, const CombinedUnit&) = default;
};

/// A rule that changed something, and what it changed.
struct RuleFiring {
    std::string rule_id;
    RuleKind kind{RuleKind::Dominance};
    std::vector<int> aus;
    std::string source;
    bool confirmed{false};
    std::vector<IntensityChange> changes;  ///< implication, exclusive, dominance
    std::vector<CombinedUnit> combined;    ///< combination
    std::string summary;                   ///< one readable line for logs and the CLI
};

struct BlendResult {
    Expression input;   ///< as given
    Expression output;  ///< the refined AU set, ascending by AU, left before right
    std::vector<CombinedUnit> combinations;
    std::vector<RuleFiring> trace;  ///< in the order the rules fired

    /// True when `unit` of `output` is represented by a combination and must not be mixed alone.
    bool isCombined(const AuActivation& unit) const;
};

class Blender {
  public:
    static constexpr std::string_view kFormat = "facsimile.cooccurrence-rules";
    static constexpr int kVersion = 1;
    static constexpr float kDefaultEpsilon = 0.01f;

    /// No rules: apply() only normalises the set (sorted, sides merged).
    Blender() = default;
    /// Throws RulesError naming the rule index and field for an invalid rule.
    explicit Blender(std::vector<Rule> rules, float epsilon = kDefaultEpsilon);

    /// Reads a rules file. Throws RulesError naming the file, the rule index and the field.
    static Blender load(const std::filesystem::path& path);
    /// As load, from text; `origin` names the source in messages.
    static Blender parse(std::string_view json_text, const std::string& origin);

    /// Applies the rules. `library` decides which combination rules may fire; without one, none.
    BlendResult apply(const Expression& input, const AuLibrary* library = nullptr) const;

    const std::vector<Rule>& rules() const { return rules_; }
    const Rule* find(std::string_view id) const;
    float epsilon() const { return epsilon_; }

  private:
    std::vector<Rule> rules_;
    float epsilon_{kDefaultEpsilon};
};

}  // namespace facsimile::facs
