#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

#include "facs/blender.hpp"
#include "facs/library.hpp"

using namespace facsimile::facs;

namespace facs_test {
ChannelSet rigChannels();
std::filesystem::path dataDir();
}  // namespace facs_test

namespace {

Rule dominance(const std::string& id, int dominant, int masked, float strength = 1.0f) {
    Rule rule;
    rule.id = id;
    rule.kind = RuleKind::Dominance;
    rule.source = "test";
    rule.note = "test rule";
    rule.dominant = dominant;
    rule.masked = masked;
    rule.strength = strength;
    return rule;
}

Rule exclusive(const std::string& id, std::vector<int> alternatives) {
    Rule rule;
    rule.id = id;
    rule.kind = RuleKind::Exclusive;
    rule.source = "test";
    rule.note = "test rule";
    rule.alternatives = std::move(alternatives);
    return rule;
}

Rule implication(const std::string& id, int trigger, int implied, float fraction = 1.0f,
                 float min_intensity = 0.0f) {
    Rule rule;
    rule.id = id;
    rule.kind = RuleKind::Implication;
    rule.source = "test";
    rule.note = "test rule";
    rule.trigger = trigger;
    rule.implied = implied;
    rule.fraction = fraction;
    rule.min_intensity = min_intensity;
    return rule;
}

Rule combination(const std::string& key) {
    Rule rule;
    rule.id = key;
    rule.kind = RuleKind::Combination;
    rule.source = "test";
    rule.note = "test rule";
    rule.combination = *AuKey::parse(key);
    return rule;
}

std::string refined(const Blender& blender, std::string_view text,
                    const AuLibrary* library = nullptr) {
    return formatFacs(blender.apply(parseExpression(text), library).output);
}

std::string rulesError(const std::string& rules, const std::string& extra = "") {
    try {
        Blender::parse(R"({"format": "facsimile.cooccurrence-rules", "version": 1, )" + extra +
                           R"("rules": [)" + rules + "]}",
                       "rules.json");
    } catch (const RulesError& error) {
        return error.what();
    }
    FAIL("expected a RulesError");
    return {};
}

const char* const kCommon = R"("source": "s", "note": "n", "confirmed": true)";

std::string rule(const std::string& fields) {
    return std::string("{") + kCommon + ", " + fields + "}";
}

}  // namespace

TEST_CASE("dominance attenuates the masked AU by the dominant one's intensity") {
    const Blender blender({dominance("9-masks-10", 9, 10)});
    CHECK(refined(blender, "9+10") == "9");
    CHECK(refined(blender, "9B+10") == "9B+10C");  // 1 * (1 - 0.4) = 0.6
    CHECK(refined(blender, "10+9:0.5") == "9:0.5+10:0.5");
    CHECK(refined(blender, "10") == "10");
    CHECK(refined(blender, "9") == "9");
    CHECK(refined(blender, "9:0.995+10") == "9:0.995");  // 0.005 is below epsilon: dropped

    const Blender half({dominance("half", 9, 10, 0.5f)});
    CHECK(refined(half, "9+10") == "9+10:0.5");

    const BlendResult result = blender.apply(parseExpression("9+10C"));
    REQUIRE(result.trace.size() == 1);
    const RuleFiring& firing = result.trace[0];
    CHECK(firing.rule_id == "9-masks-10");
    CHECK(firing.kind == RuleKind::Dominance);
    CHECK(firing.aus == std::vector<int>{9, 10});
    CHECK(firing.source == "test");
    REQUIRE(firing.changes.size() == 1);
    CHECK(firing.changes[0] == IntensityChange{10, Side::Both, 0.6f, std::nullopt});
    CHECK(firing.summary == "9 masks 10: 10: 0.6 -> dropped");
    CHECK(result.input == parseExpression("9+10C"));
}

TEST_CASE("exclusive keeps the strongest alternative, ties go to the first listed") {
    const Blender blender({exclusive("51@52", {51, 52}), exclusive("three", {61, 62, 63})});
    CHECK(refined(blender, "51+52") == "51");
    CHECK(refined(blender, "52+51") == "51");
    CHECK(refined(blender, "51B+52C") == "52C");
    CHECK(refined(blender, "52") == "52");
    CHECK(refined(blender, "61A+62B+63A") == "62B");

    const BlendResult result = blender.apply(parseExpression("51B+52C"));
    REQUIRE(result.trace.size() == 1);
    CHECK(result.trace[0].kind == RuleKind::Exclusive);
    CHECK(result.trace[0].changes ==
          std::vector<IntensityChange>{{51, Side::Both, 0.4f, std::nullopt}});
    CHECK(result.trace[0].summary == "51@52: 51: 0.4 -> dropped");
    CHECK(blender.apply(parseExpression("52")).trace.empty());
}

TEST_CASE("implication brings an absent AU at a fraction of its trigger") {
    const Blender blender({implication("16-brings-25", 16, 25, 1.0f, 0.6f)});
    CHECK(refined(blender, "16") == "16+25");
    CHECK(refined(blender, "16D") == "16D+25D");
    CHECK(refined(blender, "16C") == "16C+25C");
    CHECK(refined(blender, "16B") == "16B");        // below the threshold
    CHECK(refined(blender, "16+25A") == "16+25A");  // already present: untouched
    CHECK(refined(blender, "L16") == "L16+L25");

    const BlendResult result = blender.apply(parseExpression("16D"));
    REQUIRE(result.trace.size() == 1);
    CHECK(result.trace[0].changes ==
          std::vector<IntensityChange>{{25, Side::Both, std::nullopt, 0.8f}});
    CHECK(result.trace[0].summary == "16 brings 25 from 0.6: 25: added at 0.8");

    const Blender half({implication("half", 16, 25, 0.5f)});
    CHECK(refined(half, "16") == "16+25:0.5");
    CHECK(refined(half, "16:0.01") == "16:0.01");  // 0.005 would be below epsilon
}

TEST_CASE("rules act on each side of the face separately") {
    const Blender blender({exclusive("12@15", {12, 15})});
    CHECK(refined(blender, "L12+R15") == "L12+R15");
    CHECK(refined(blender, "12+R15") == "12");         // right: tie, 12 is listed first
    CHECK(refined(blender, "12B+R15") == "L12B+R15");  // right: 15 is stronger

    const BlendResult result = blender.apply(parseExpression("12B+R15"));
    REQUIRE(result.trace.size() == 1);
    CHECK(result.trace[0].changes ==
          std::vector<IntensityChange>{{12, Side::Right, 0.4f, std::nullopt}});
    CHECK(result.trace[0].summary == "12@15: R12: 0.4 -> dropped");

    const Blender masking({dominance("9-masks-10", 9, 10)});
    CHECK(refined(masking, "L9+10") == "L9+R10");
    CHECK(refined(masking, "L12+R12") == "L12+R12");  // written per side: stays per side
}

TEST_CASE("kinds run in order: implication, exclusive, dominance") {
    // Listed in the opposite order on purpose: 16 first brings 25, which 26 then masks.
    const Blender blender({dominance("26-masks-25", 26, 25, 0.5f), implication("16->25", 16, 25)});
    const BlendResult result = blender.apply(parseExpression("16+26"));
    CHECK(formatFacs(result.output) == "16+25:0.5+26");
    REQUIRE(result.trace.size() == 2);
    CHECK(result.trace[0].rule_id == "16->25");
    CHECK(result.trace[1].rule_id == "26-masks-25");
    CHECK(result.trace[1].changes == std::vector<IntensityChange>{{25, Side::Both, 1.0f, 0.5f}});
}

TEST_CASE("a calibrated combination replaces its parts in the mixer, not in the AU set") {
    AuLibrary library(facs_test::rigChannels());
    library.record(AuKey(1), {{"Left_Frontalis_Inner", 1.0f}});
    library.record(AuKey(2), {{"Left_Frontalis_Outer", 1.0f}});
    library.record(AuKey({1, 2}), {{"Left_Frontalis_Major", 1.0f}});
    const Blender blender({combination("1+2"), combination("1+4")});

    const BlendResult result = blender.apply(parseExpression("1+2B+5"), &library);
    CHECK(formatFacs(result.output) == "1+2B+5");
    CHECK(result.combinations == std::vector<CombinedUnit>{{AuKey({1, 2}), 0.4f, Side::Both}});
    CHECK(result.isCombined({1, 1.0f, Side::Both}));
    CHECK(result.isCombined({2, 0.4f, Side::Both}));
    CHECK_FALSE(result.isCombined({5, 1.0f, Side::Both}));
    REQUIRE(result.trace.size() == 1);
    CHECK(result.trace[0].kind == RuleKind::Combination);
    CHECK(result.trace[0].combined == result.combinations);
    CHECK(result.trace[0].summary == "1+2 combined: the mixer uses (1+2)B in place of 1, 2");

    // 1+4 has a rule but no library entry; without a library nothing combines.
    CHECK(blender.apply(parseExpression("1+4"), &library).combinations.empty());
    CHECK(blender.apply(parseExpression("1+2")).combinations.empty());
    CHECK(blender.apply(parseExpression("1+5"), &library).combinations.empty());
}

TEST_CASE("the largest calibrated combination wins and an AU serves one combination") {
    AuLibrary library(facs_test::rigChannels());
    for (const char* key : {"1+2", "1+4", "1+2+4"})
        library.record(*AuKey::parse(key), {{"Left_Frontalis_Major", 1.0f}});
    const Blender blender({combination("1+2"), combination("1+4"), combination("1+2+4")});
    const BlendResult all = blender.apply(parseExpression("1+2+4"), &library);
    CHECK(all.combinations == std::vector<CombinedUnit>{{AuKey({1, 2, 4}), 1.0f, Side::Both}});
    const BlendResult two = blender.apply(parseExpression("1+4"), &library);
    CHECK(two.combinations == std::vector<CombinedUnit>{{AuKey({1, 4}), 1.0f, Side::Both}});
}

TEST_CASE("combinations respect sides") {
    AuLibrary library(facs_test::rigChannels());
    library.record(AuKey({1, 2}), {{"Left_Frontalis_Major", 1.0f}});
    const Blender blender({combination("1+2")});

    const BlendResult one_side = blender.apply(parseExpression("1+L2"), &library);
    CHECK(one_side.combinations == std::vector<CombinedUnit>{{AuKey({1, 2}), 1.0f, Side::Left}});
    // 1 splits: its left half goes into the combination, its right half stays alone.
    CHECK(formatFacs(one_side.output) == "L1+R1+L2");
    CHECK(one_side.isCombined({1, 1.0f, Side::Left}));
    CHECK_FALSE(one_side.isCombined({1, 1.0f, Side::Right}));

    const BlendResult per_side = blender.apply(parseExpression("L1+R1+L2+R2B"), &library);
    CHECK(per_side.combinations == std::vector<CombinedUnit>{{AuKey({1, 2}), 1.0f, Side::Left},
                                                             {AuKey({1, 2}), 0.4f, Side::Right}});
}

TEST_CASE("without rules the blender only normalises the set") {
    const Blender none;
    CHECK(refined(none, "12+R1+L1+4") == "L1+R1+4+12");
    CHECK(none.apply(parseExpression("9+10")).trace.empty());
    // Hand-built duplicates merge to the larger intensity.
    const Expression duplicated{{{12, 0.4f, Side::Both}, {12, 0.8f, Side::Both}}};
    CHECK(formatFacs(none.apply(duplicated).output) == "12D");
}

TEST_CASE("the shipped co-occurrence rules load and cite their sources") {
    const Blender blender = Blender::load(facs_test::dataDir() / "facs/cooccurrence.json");
    REQUIRE_FALSE(blender.rules().empty());
    std::set<std::string> ids;
    for (const Rule& rule : blender.rules()) {
        CAPTURE(rule.id);
        CHECK(ids.insert(rule.id).second);
        CHECK_FALSE(rule.source.empty());
        CHECK_FALSE(rule.note.empty());
    }
    const Rule* nine = blender.find("9-masks-10");
    REQUIRE(nine);
    CHECK(nine->kind == RuleKind::Dominance);
    CHECK_FALSE(nine->confirmed);  // the research could not confirm the FACS text
    for (const char* id : {"51@52", "53@54", "55@56", "57@58", "61@62", "63@64", "12@15"})
        CHECK(blender.find(id)->kind == RuleKind::Exclusive);
    CHECK(blender.find("27-masks-26")->dominant == 27);
    CHECK(blender.find("16-brings-25")->kind == RuleKind::Implication);
    for (const char* id : {"1+2", "1+4", "1+2+4", "6+12"})
        CHECK(blender.find(id)->kind == RuleKind::Combination);

    CHECK(refined(blender, "26+27") == "27");
    CHECK(refined(blender, "5+43") == "43");
    CHECK(refined(blender, "7+45") == "45");
    CHECK(refined(blender, "53B+54") == "54");
}

TEST_CASE("the shipped rules on the paper's Table 4 inputs only keep, drop or imply AUs") {
    // Table 4 cannot come from FACS rules (docs/facs.md); check the rule semantics instead: no
    // AU appears that is neither in the input nor implied by an implication rule, and happiness
    // keeps 12.
    const Blender blender = Blender::load(facs_test::dataDir() / "facs/cooccurrence.json");
    std::set<int> implied;
    for (const Rule& rule : blender.rules())
        if (rule.kind == RuleKind::Implication) implied.insert(rule.implied);
    for (const char* input : {"1+2+5+15+16+20+26", "1+2+4+5+15+20+26", "2+4+9+15+17",
                              "2+4+7+9+10+20+26", "1+6+12+14", "1+4+15+23"}) {
        CAPTURE(input);
        const Expression given = parseExpression(input);
        const BlendResult result = blender.apply(given);
        for (const AuActivation& unit : result.output.units) {
            const bool was_given = given.find(unit.au) != nullptr;
            CHECK((was_given || implied.count(unit.au) == 1));
            CHECK(unit.au != 11);
        }
    }
    CHECK(refined(blender, "1+6+12+14") == "1+6+12+14");
    CHECK(refined(blender, "2+4+7+9+10+20+26") == "2+4+7+9+20+26");          // 9 masks 10
    CHECK(refined(blender, "1+2+5+15+16+20+26") == "1+2+5+15+16+20+25+26");  // 16 brings 25
}

TEST_CASE("rules file errors name the file, the rule index and the field") {
    struct Case {
        std::string rules;
        std::string message;
    };
    const Case cases[] = {
        {rule(R"("id": "a", "kind": "dominance", "dominant": 9, "masked": 3)"),
         "rules.json: rules[0].masked: AU 3 is not a FACS code"},
        {rule(R"("id": "a", "kind": "dominance", "dominant": 9, "masked": "10")"),
         "rules.json: rules[0].masked: expected an AU number, got string \"10\""},
        {rule(R"("id": "a", "kind": "dominance", "dominant": 9)"),
         "rules.json: rules[0].masked: missing"},
        {rule(R"("id": "a", "kind": "dominance", "dominant": 9, "masked": 9)"),
         "rules.json: rules[0].masked: an AU cannot mask itself"},
        {rule(R"("id": "a", "kind": "dominance", "dominant": 9, "masked": 10, "strength": 1.5)"),
         "rules.json: rules[0].strength: 1.5 is outside (0, 1]"},
        {rule(R"("id": "a", "kind": "dominance", "dominant": 9, "masked": 10, "mask": 1)"),
         "rules.json: rules[0].\"mask\": unknown field (expected \"id\", \"kind\", \"source\", "
         "\"note\", \"confirmed\", \"dominant\", \"masked\", \"strength\")"},
        {rule(R"("id": "a", "kind": "exclusive", "alternatives": [51])"),
         "rules.json: rules[0].alternatives: needs at least two AUs"},
        {rule(R"("id": "a", "kind": "exclusive", "alternatives": [51, 51])"),
         "rules.json: rules[0].alternatives: AU 51 appears twice"},
        {rule(R"("id": "a", "kind": "exclusive", "alternatives": 51)"),
         "rules.json: rules[0].alternatives: expected an array of AU numbers, got 51"},
        {rule(R"("id": "a", "kind": "implication", "trigger": 16, "implied": 25, "fraction": 0)"),
         "rules.json: rules[0].fraction: 0 is outside (0, 1]"},
        {rule(R"("id": "a", "kind": "implication", "trigger": 16, "implied": 25,
                 "min_intensity": 2)"),
         "rules.json: rules[0].min_intensity: 2 is outside 0..1"},
        {rule(R"("id": "a", "kind": "combination", "combination": "12")"),
         "rules.json: rules[0].combination: needs two or more AUs, e.g. \"1+2\""},
        {rule(R"("id": "a", "kind": "combination", "combination": "2+1")"),
         "rules.json: rules[0].combination: combination parts must be in ascending order "
         "(write \"1+2\")"},
        {rule(R"("id": "a", "kind": "masking", "dominant": 9, "masked": 10)"),
         "rules.json: rules[0].kind: \"masking\" is not one of implication, exclusive, "
         "dominance, combination"},
        {R"({"id": "a", "kind": "exclusive", "alternatives": [51, 52], "note": "n",
             "confirmed": true})",
         "rules.json: rules[0].source: missing"},
        {R"({"id": "a", "kind": "exclusive", "alternatives": [51, 52], "source": "", "note": "n",
             "confirmed": true})",
         "rules.json: rules[0].source: missing or empty (every rule cites its source)"},
        {R"({"id": "a", "kind": "exclusive", "alternatives": [51, 52], "source": "s",
             "note": "n", "confirmed": "yes"})",
         "rules.json: rules[0].confirmed: expected true or false, got string \"yes\""},
        {rule(R"("id": "a", "kind": "exclusive", "alternatives": [51, 52])") + "," +
             rule(R"("id": "a", "kind": "exclusive", "alternatives": [53, 54])"),
         "rules.json: rules[1].id: \"a\" is already the id of rules[0]"},
        {"12", "rules.json: rules[0]: expected an object, got 12"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.rules);
        CHECK(rulesError(c.rules) == c.message);
    }
    CHECK(rulesError("", R"("epsilon": 0.7, )") == "rules.json: epsilon: 0.7 is outside [0, 0.5)");
    CHECK(rulesError("", R"("extra": 1, )").find("rules.json: \"extra\": unknown field") == 0);
    CHECK_THROWS_WITH_AS(
        Blender::parse(R"({"format": "facsimile.cooccurrence-rules", "version": 3, "rules": []})",
                       "rules.json"),
        "rules.json: version 3 was written by a newer facsimile (this one reads version 1)",
        RulesError);
    CHECK_THROWS_WITH_AS(Blender({dominance("x", 9, 3)}),
                         "rules[0].masked: AU 3 is not a FACS code", RulesError);
}
