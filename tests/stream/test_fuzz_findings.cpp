// Source files the fuzzers (tests/fuzz/fuzz_script.cpp, fuzz_openface.cpp; docs/reliability.md)
// found to escape the documented errors or to load into something the server cannot serve.

#include <doctest/doctest.h>

#include <sstream>
#include <string>

#include "facs/expressions.hpp"
#include "stream/source.hpp"

using namespace facsimile;
using stream::SourceError;

namespace {

facs::ExpressionSet names() {
    return facs::ExpressionSet::parse(R"({"format": "facsimile.expressions", "version": 1,
        "expressions": {"surprise": "1+2+5+15+16+20+26", "fear": "1+2+4+5+15+20+26"}})",
                                      "test expressions");
}

stream::StreamSource parseCsv(const std::string& text) {
    std::istringstream input(text);
    return stream::parseOpenFaceCsv(input, "clip.csv");
}

}  // namespace

TEST_CASE("a script line that is not UTF-8 is a SourceError with its line and column") {
    // Found by fuzz_script: quoting the unknown name for the message threw nlohmann's type_error
    // 316 (invalid UTF-8), which escaped parseScript and `serve` printed a JSON library error.
    const facs::ExpressionSet set = names();
    try {
        stream::parseScript("fear\n  surpris\xe9\n", "talk.txt", &set);
        FAIL("a script with an unknown name loaded");
    } catch (const SourceError& error) {
        const std::string message = error.what();
        CHECK(message.find("talk.txt:2:3: unknown expression") == 0);
        CHECK(message.find("(known: surprise, fear)") != std::string::npos);
    }
}

TEST_CASE("an OpenFace timestamp too far from the first frame is refused with its line") {
    // The server turns frame times into timer deadlines; 1e300 s would overflow them (undefined
    // behaviour in the duration conversion), so the reader bounds them.
    const char* header = "timestamp, success, AU12_r\n";
    CHECK_THROWS_WITH_AS(parseCsv(std::string(header) + "0, 1, 2\n1e300, 1, 2\n"),
                         "clip.csv:3: timestamp 1e300 is more than 10000000 s after the first "
                         "frame's",
                         SourceError);
    CHECK_THROWS_WITH_AS(parseCsv(std::string(header) + "-1.7e308, 1, 2\n1.7e308, 1, 2\n"),
                         doctest::Contains("clip.csv:3: timestamp 1.7e308 is more than"),
                         SourceError);
    // Up to the limit is a (long) clip like any other.
    // Appended rather than `std::string(header) + "..."`: on that temporary GCC 12 reports a
    // false -Warray-bounds once the test is inlined into a unity batch.
    std::string clip = header;
    clip += "5, 1, 2\n10000005, 1, 2\n";
    const stream::StreamSource source = parseCsv(clip);
    CHECK(source.durationSeconds() == doctest::Approx(stream::kMaxSourceSeconds));
}
