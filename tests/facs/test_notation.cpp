#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "facs/au_key.hpp"
#include "facs/notation.hpp"

using namespace facsimile::facs;

namespace {

/// The NotationError that parsing `text` throws; fails the test when it parses.
NotationError parseFailure(std::string_view text) {
    try {
        parseExpression(text);
    } catch (const NotationError& error) {
        return error;
    }
    FAIL("expected a NotationError for \"" << std::string(text) << "\"");
    return NotationError(0, "");
}

std::vector<int> codes(const Expression& expression) {
    std::vector<int> result;
    for (const AuActivation& unit : expression.units) result.push_back(unit.au);
    return result;
}

}  // namespace

TEST_CASE("FACS codes are 1-64 without the numbers FACS never assigned") {
    for (int au : {3, 40, 47, 48, 49, 50, 59, 60, 0, 65, -1, 99}) CHECK_FALSE(isFacsCode(au));
    for (int au : {1, 2, 4, 39, 41, 46, 51, 58, 61, 64}) CHECK(isFacsCode(au));
    CHECK(allFacsCodes().size() == 56);
}

TEST_CASE("the paper's packet form parses at full intensity") {
    const Expression happiness = parseExpression("{1,6,12,14}");
    CHECK(codes(happiness) == std::vector<int>{1, 6, 12, 14});
    for (const AuActivation& unit : happiness.units) {
        CHECK(unit.intensity == 1.0f);
        CHECK(unit.side == Side::Both);
    }
    CHECK(parseExpression("1,6,12,14") == happiness);
    CHECK(parseExpression(" { 1 , 6 ,12, 14 } ") == happiness);
    CHECK(parseExpression("1+6+12+14") == happiness);
    CHECK(parseExpression("1+6,12+14") == happiness);
}

TEST_CASE("FACS notation: intensity letters, sides and explicit values") {
    const Expression e = parseExpression("1+2+5B+26");
    REQUIRE(e.units.size() == 4);
    CHECK(e.units[2].au == 5);
    CHECK(e.units[2].intensity == 0.4f);
    CHECK(e.units[3].intensity == 1.0f);

    CHECK(parseExpression("12A").units[0].intensity == 0.2f);
    CHECK(parseExpression("12C").units[0].intensity == 0.6f);
    CHECK(parseExpression("12D").units[0].intensity == 0.8f);
    CHECK(parseExpression("12E").units[0].intensity == 1.0f);
    CHECK(parseExpression("12c").units[0].intensity == 0.6f);

    const AuActivation left = parseExpression("L12").units[0];
    CHECK(left == AuActivation{12, 1.0f, Side::Left});
    CHECK(parseExpression("R12C").units[0] == AuActivation{12, 0.6f, Side::Right});
    CHECK(parseExpression("l12").units[0].side == Side::Left);

    CHECK(parseExpression("12:0.75").units[0] == AuActivation{12, 0.75f, Side::Both});
    CHECK(parseExpression("L12:0.3").units[0] == AuActivation{12, 0.3f, Side::Left});
    CHECK(parseExpression("12 : .5").units[0].intensity == 0.5f);
    CHECK(parseExpression("12:0").units[0].intensity == 0.0f);
    CHECK(parseExpression("12:1").units[0].intensity == 1.0f);
}

TEST_CASE("the neutral face is an empty text") {
    CHECK(parseExpression("").empty());
    CHECK(parseExpression("   ").empty());
    CHECK(parseExpression("{}").empty());
    CHECK(parseExpression(" { } ").empty());
    CHECK(formatFacs(Expression{}) == "");
    CHECK(formatPacket(Expression{}) == "{}");
}

TEST_CASE("parse errors carry the offending position and a reason") {
    struct Case {
        const char* text;
        std::size_t position;
        const char* reason;
    };
    const Case cases[] = {
        {"1+99", 2, "AU 99 is not a FACS code"},
        {"{1,3}", 3, "AU 3 is not a FACS code"},
        {"40", 0, "AU 40 is not a FACS code"},
        {"0", 0, "AU 0 is not a FACS code"},
        {"1+123456789012345", 2, "AU 123456789012345 is not a FACS code"},
        {"12:1.7", 3, "intensity 1.7 is outside 0..1"},
        {"1+ 12 : 2", 8, "intensity 2 is outside 0..1"},
        {"1+%", 2, "unexpected '%'"},
        {"1++2", 2, "empty token"},
        {"+1", 0, "empty token"},
        {"1+", 2, "empty token"},
        {"{1,,2}", 3, "empty token"},
        {"{1,}", 3, "empty token"},
        {"12+L12", 3, "AU 12 appears twice"},
        {"1,6,12,6", 7, "AU 6 appears twice"},
        {"L12+L12B", 4, "L12 appears twice"},
        {"12:", 3, "expected an intensity after ':'"},
        {"12:x", 3, "expected an intensity after ':', not 'x'"},
        {"12C:0.5", 3, "AU 12 has both an intensity letter and a value"},
        {"12F", 2, "unexpected 'F' (intensity letters are A to E)"},
        {"12L", 2, "unexpected 'L' (write the side first: L12)"},
        {"L+12", 1, "expected an AU number after the side"},
        {"1 2", 2, "expected '+' or ',' before '2'"},
        {"{1,2", 4, "missing '}' to close the '{' at 0"},
        {"1,2}", 3, "unexpected '}' without an opening '{'"},
        {"{1}2", 3, "unexpected '2' after the expression"},
        {"{{1}}", 1, "unexpected '{'"},
        {"-2", 0, "unexpected '-'"},
        {"1;2", 1, "expected '+' or ',' before ';'"},
        {"1\x01", 1, "expected '+' or ',' before byte 0x01"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.text);
        const NotationError error = parseFailure(c.text);
        CHECK(error.position() == c.position);
        CHECK(error.reason() == c.reason);
        CHECK(std::string(error.what()).find(c.reason) != std::string::npos);
    }
}

TEST_CASE("left and right of one AU are not a duplicate") {
    const Expression e = parseExpression("L12+R12B");
    REQUIRE(e.units.size() == 2);
    CHECK(e.units[0] == AuActivation{12, 1.0f, Side::Left});
    CHECK(e.units[1] == AuActivation{12, 0.4f, Side::Right});
    CHECK(e.find(12, Side::Right)->intensity == 0.4f);
    CHECK(e.find(12, Side::Both) == nullptr);
}

TEST_CASE("formatting writes letters only for exact letter values") {
    CHECK(formatFacs(parseExpression("1+2+5B+26")) == "1+2+5B+26");
    CHECK(formatFacs(parseExpression("L12")) == "L12");
    CHECK(formatFacs(parseExpression("L12C")) == "L12C");
    CHECK(formatFacs(parseExpression("12:0.75")) == "12:0.75");
    CHECK(formatFacs(parseExpression("12:0.6")) == "12C");
    CHECK(formatFacs(parseExpression("12E")) == "12");
    CHECK(formatFacs(parseExpression("12:0.60001")) == "12:0.60001");
    CHECK(formatFacs(parseExpression("12:0")) == "12:0");
    CHECK(formatPacket(parseExpression("1 + 6 + L12:0.5 + R12")) == "{1,6,L12:0.5,R12}");
    CHECK(intensityLetter(0.4f) == 'B');
    CHECK(intensityLetter(0.41f) == '\0');
    CHECK(letterIntensity('d') == 0.8f);
    CHECK_THROWS_AS(letterIntensity('F'), std::invalid_argument);
}

TEST_CASE("the six basic expressions have the paper's packet sizes") {
    struct Case {
        const char* name;
        const char* aus;
        std::size_t bytes;
    };
    const Case cases[] = {{"surprise", "1+2+5+15+16+20+26", 19}, {"fear", "1+2+4+5+15+20+26", 18},
                          {"disgust", "2+4+9+15+17", 13},        {"anger", "2+4+7+9+10+20+26", 18},
                          {"happiness", "1+6+12+14", 11},        {"sadness", "1+4+15+23", 11}};
    for (const Case& c : cases) {
        CAPTURE(c.name);
        const std::string packet = formatPacket(parseExpression(c.aus));
        CHECK(packet.size() == c.bytes);
        CHECK(packet.front() == '{');
        CHECK(packet.find(' ') == std::string::npos);
    }
    CHECK(formatPacket(parseExpression("1+6+12+14")) == "{1,6,12,14}");
}

TEST_CASE("parse, format, parse round-trips for random expressions") {
    std::mt19937 random(20160224);
    const std::vector<int>& all = allFacsCodes();
    std::uniform_int_distribution<int> count_dist(0, 12);
    std::uniform_int_distribution<int> kind_dist(0, 3);
    std::uniform_int_distribution<int> side_dist(0, 3);
    std::uniform_real_distribution<float> value_dist(0.0f, 1.0f);
    std::uniform_int_distribution<int> letter_dist(0, 4);

    const auto intensity = [&] {
        switch (kind_dist(random)) {
            case 0:
                return 1.0f;
            case 1:
                return letterIntensity(static_cast<char>('A' + letter_dist(random)));
            case 2:
                return std::round(value_dist(random) * 100.0f) / 100.0f;
            default:
                return value_dist(random);
        }
    };
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<int> pool = all;
        std::shuffle(pool.begin(), pool.end(), random);
        Expression expression;
        const int count = count_dist(random);
        for (int i = 0; i < count; ++i) {
            const int au = pool[static_cast<std::size_t>(i)];
            // Head and eye positions have no sides (the notation refuses L51).
            switch (isHeadOrEyePosition(au) ? 0 : side_dist(random)) {
                case 0:
                case 1:
                    expression.units.push_back({au, intensity(), Side::Both});
                    break;
                case 2:
                    expression.units.push_back({au, intensity(), Side::Left});
                    break;
                default:
                    expression.units.push_back({au, intensity(), Side::Right});
                    if (side_dist(random) == 0)
                        expression.units.push_back({au, intensity(), Side::Left});
            }
        }
        const std::string facs = formatFacs(expression);
        const std::string packet = formatPacket(expression);
        CAPTURE(facs);
        CHECK(parseExpression(facs) == expression);
        CHECK(parseExpression(packet) == expression);
        CHECK(formatFacs(parseExpression(facs)) == facs);
        CHECK(formatPacket(parseExpression(facs)) == packet);
    }
}

TEST_CASE("AU keys parse, order numerically and reject non-codes") {
    CHECK(AuKey::parse("12")->au() == 12);
    CHECK(AuKey::parse("1+4")->parts() == std::vector<int>{1, 4});
    CHECK(AuKey::parse("1+2+4")->toString() == "1+2+4");

    std::string reason;
    CHECK_FALSE(AuKey::parse("3", &reason));
    CHECK(reason == "AU 3 is not a FACS code");
    CHECK_FALSE(AuKey::parse("4+1", &reason));
    CHECK(reason == "combination parts must be in ascending order (write \"1+4\")");
    CHECK_FALSE(AuKey::parse("1+1", &reason));
    CHECK(reason == "AU 1 appears twice");
    CHECK_FALSE(AuKey::parse("012", &reason));
    CHECK(reason == "AU \"012\" has a leading zero");
    CHECK_FALSE(AuKey::parse("1+", &reason));
    CHECK_FALSE(AuKey::parse("", &reason));
    CHECK_FALSE(AuKey::parse("x", &reason));
    CHECK_FALSE(AuKey::parse(" 1", &reason));
    CHECK_THROWS_AS(AuKey(3), std::invalid_argument);

    std::vector<AuKey> keys{AuKey(2), AuKey({1, 4}),    AuKey(12), AuKey({1, 2}),
                            AuKey(1), AuKey({1, 2, 4}), AuKey(10)};
    std::sort(keys.begin(), keys.end());
    std::vector<std::string> order;
    for (const AuKey& key : keys) order.push_back(key.toString());
    CHECK(order == std::vector<std::string>{"1", "1+2", "1+2+4", "1+4", "2", "10", "12"});
}
