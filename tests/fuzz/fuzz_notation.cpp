// FACS notation: "1+2+5B+26", "{1,6,12,14}", "L12:0.75". Checks the parser's guarantees (FACS
// codes only, intensities in 0..1, no AU twice on a side) and that both text forms read back.

#include <string>

#include "facs/au_key.hpp"
#include "facs/notation.hpp"
#include "fuzz_support.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text = fuzz::asText(data, size);
    facs::Expression expression;
    try {
        expression = facs::parseExpression(text);
    } catch (const facs::NotationError& error) {
        FUZZ_CHECK(error.position() <= text.size());
        FUZZ_CHECK(!error.reason().empty());
        return 0;
    }
    for (std::size_t i = 0; i < expression.units.size(); ++i) {
        const facs::AuActivation& unit = expression.units[i];
        FUZZ_CHECK(facs::isFacsCode(unit.au));
        FUZZ_CHECK(unit.intensity >= 0.0f && unit.intensity <= 1.0f);
        for (std::size_t j = 0; j < i; ++j) {
            const facs::AuActivation& earlier = expression.units[j];
            FUZZ_CHECK(earlier.au != unit.au ||
                       (earlier.side != unit.side && earlier.side != facs::Side::Both &&
                        unit.side != facs::Side::Both));
        }
    }
    FUZZ_CHECK(facs::parseExpression(facs::formatFacs(expression)) == expression);
    FUZZ_CHECK(facs::parseExpression(facs::formatPacket(expression)) == expression);
    return 0;
}
