// Inputs the fuzzers (tests/fuzz, docs/reliability.md) found to crash or mislead the FACS
// loaders and the notation parser, each kept as a regression test with the behaviour now required.

#include <doctest/doctest.h>

#include <string>
#include <string_view>

#include "facs/blender.hpp"
#include "facs/expressions.hpp"
#include "facs/library.hpp"
#include "facs/notation.hpp"

using namespace facsimile::facs;

namespace facs_test {
ChannelSet rigChannels();
}

namespace {

const char* const kNames = R"({"format": "facsimile.expressions", "version": 1,
    "expressions": {"surprise": "1+2+5B+26", "happiness": "1+6+12+14"}})";

template <class Error, class Function>
std::string errorOf(Function function) {
    try {
        function();
    } catch (const Error& error) {
        return error.what();
    }
    FAIL("expected an exception");
    return {};
}

}  // namespace

TEST_CASE("notation made only of whitespace is the neutral face and reads nothing past its end") {
    // Found by fuzz_notation: " " read the byte after the text to look for '{'. A view into a
    // longer buffer whose next byte is '{' was then taken for an unclosed packet.
    const std::string buffer = "   {";
    CHECK(parseExpression(std::string_view(buffer.data(), 3)).empty());
    CHECK(parseExpression(std::string_view()).empty());  // no bytes at all, not even a NUL
    CHECK(parseExpression(" \t\n").empty());
}

TEST_CASE("a name that is not UTF-8 is reported as an unknown expression, not a JSON error") {
    // Found by fuzz_script: a Latin-1 script line made the message's quoting throw
    // nlohmann::type_error 316 instead of NotationError.
    const ExpressionSet names = ExpressionSet::parse(kNames, "expressions.json");
    try {
        names.resolve("surpris\x8e");
        FAIL("resolved a name that does not exist");
    } catch (const NotationError& error) {
        CHECK(error.reason().find("unknown expression") != std::string::npos);
        CHECK(error.reason().find("surprise, happiness") != std::string::npos);
    }
}

TEST_CASE("an activation too small for a float is not stored as a zero") {
    // Found by fuzz_au_library: 1e-50 is not 0 as a double but is as a float, so the entry held
    // a zero activation, which the library promises never to store.
    const AuLibrary library = AuLibrary::parse(
        R"({"format": "facsimile.au-library", "version": 1,
            "units": {"12": {"muscles": {"Jaw": 1e-50, "Left_Zygomatic_Major": 1.1}}}})",
        "au_library.json", facs_test::rigChannels());
    CHECK(library.find(12)->muscles ==
          std::map<std::string, float>{{"Left_Zygomatic_Major", 1.1f}});
}

TEST_CASE("a version too large for a signed integer is newer, not invalid") {
    const std::string message = errorOf<LibraryError>([] {
        AuLibrary::parse(R"({"format": "facsimile.au-library", "version": 18446744073709551615,
                             "units": {}})",
                         "au_library.json", facs_test::rigChannels());
    });
    CHECK(message ==
          "au_library.json: version 18446744073709551615 was written by a newer facsimile (this "
          "one reads version 1)");
    CHECK(errorOf<LibraryError>([] {
              AuLibrary::parse(R"({"format": "facsimile.au-library", "version": -3, "units": {}})",
                               "au_library.json", facs_test::rigChannels());
          }) == "au_library.json: version: -3 is not a valid version");
}

TEST_CASE("a number too large for JSON or for a float is a named error, not a crash") {
    // 1e400 overflows a double: nlohmann reports it as out_of_range rather than a parse error.
    CHECK(errorOf<LibraryError>([] {
              AuLibrary::parse(R"({"format": "facsimile.au-library", "version": 1,
                                   "units": {"12": {"muscles": {"Jaw": 1e400}}}})",
                               "au_library.json", facs_test::rigChannels());
          }).find("au_library.json: invalid JSON") == 0);
    // 1e300 is a double but no float: converting it would be undefined behaviour.
    const std::string message = errorOf<RulesError>([] {
        Blender::parse(R"({"format": "facsimile.cooccurrence-rules", "version": 1,
            "rules": [{"id": "big", "kind": "implication", "trigger": 6, "implied": 12,
                       "fraction": 1e300, "source": "fuzz", "confirmed": false,
                       "note": "n"}]})",
                       "rules.json");
    });
    CHECK(message.find("rules.json: ") == 0);
    CHECK(message.find("1e+300 is not a finite number") != std::string::npos);
}
