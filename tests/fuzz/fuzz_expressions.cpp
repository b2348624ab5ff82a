// The named expressions loader (data/expressions.json). Every name in a set that loads resolves
// to its expression, and its text reads as that expression.

#include <string>

#include "facs/expressions.hpp"
#include "fuzz_support.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    facs::ExpressionSet set;
    try {
        set = facs::ExpressionSet::parse(fuzz::asText(data, size), "fuzz.json");
    } catch (const facs::ExpressionSetError& error) {
        FUZZ_CHECK(std::string_view(error.what()).substr(0, 11) == "fuzz.json: ");
        return 0;
    }
    for (const facs::NamedExpression& named : set.entries()) {
        const facs::NamedExpression* found = set.find(named.name);
        FUZZ_CHECK(found == &named);
        FUZZ_CHECK(set.resolve(named.name) == named.expression);
        FUZZ_CHECK(facs::parseExpression(named.text) == named.expression);
    }
    return 0;
}
