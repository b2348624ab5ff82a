// Stream sources: scripts (notation and names, comments, errors by file:line) and OpenFace CSV
// (columns by name, intensity scaling, floor, neutral frames, timestamps, truncated files).

#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "facs/au_key.hpp"
#include "facs/expressions.hpp"
#include "skip.hpp"
#include "stream/source.hpp"

using namespace facsimile;
using stream::SourceError;
using stream::StreamSource;

namespace {

facs::ExpressionSet basicNames() {
    return facs::ExpressionSet::parse(R"({"format": "facsimile.expressions", "version": 1,
        "expressions": {"neutral": "", "surprise": "1+2+5+15+16+20+26",
                        "fear": "1+2+4+5+15+20+26", "disgust": "2+4+9+15+17",
                        "anger": "2+4+7+9+10+20+26", "happiness": "1+6+12+14",
                        "sadness": "1+4+15+23"}})",
                                      "test expressions");
}

std::filesystem::path fixturePath() {
    return std::filesystem::path(FACSIMILE_TEST_SHARED_DIR) / "fixtures" / "openface" /
           "facsvatar-demo-raw.csv";
}

/// A file in the temporary folder, removed when the test ends.
struct TempFile {
    explicit TempFile(const std::string& name, const std::string& contents)
        : path(std::filesystem::temp_directory_path() /
               ("facsimile-stream-" + std::to_string(::getpid()) + "-" + name)) {
        std::ofstream(path, std::ios::binary) << contents;
    }
    ~TempFile() {
        std::error_code ignored;
        std::filesystem::remove(path, ignored);
    }
    std::filesystem::path path;
};

StreamSource csv(const std::string& text) {
    std::istringstream input(text);
    return stream::parseOpenFaceCsv(input, "clip.csv");
}

const char* kSmallHeader =
    "frame, face_id, timestamp, confidence, success, AU01_r, AU12_r, AU26_r, AU01_c\n";

}  // namespace

TEST_CASE("a script mixes notation, packets and names; comments and blank lines are ignored") {
    const facs::ExpressionSet names = basicNames();
    const StreamSource source = stream::parseScript(
        "# greeting\n\nhappiness\n  {1,6,12,14}  \n12:0.75+L14 # half a "
        "smile\nSadness\r\nneutral\n",
        "talk.txt", &names);
    REQUIRE(source.frames.size() == 5);
    CHECK(source.kind == stream::SourceKind::Script);
    CHECK_FALSE(source.timed);
    CHECK(source.frames[0].packet == "{1,6,12,14}");
    CHECK(source.frames[0].line == 3);
    CHECK(source.frames[1].packet == "{1,6,12,14}");
    CHECK(source.frames[2].packet == "{12:0.75,L14}");
    CHECK(source.frames[3].packet == "{1,4,15,23}");
    CHECK(source.frames[4].packet == "{}");
    CHECK(source.totalBytes() == 11 + 11 + 13 + 11 + 2);
    CHECK(source.describe() == "talk.txt: 5 packets (script), 48 bytes");
}

TEST_CASE("a bad script line is reported as file:line:column with the reason") {
    const facs::ExpressionSet names = basicNames();
    CHECK_THROWS_WITH_AS(stream::parseScript("happiness\n\n  1+99\n", "talk.txt", &names),
                         "talk.txt:3:5: AU 99 is not a FACS code (in '1+99')", SourceError);
    CHECK_THROWS_WITH_AS(stream::parseScript("1+2\nhapiness\n", "talk.txt", &names),
                         doctest::Contains("talk.txt:2:1: unknown expression"), SourceError);
    CHECK_THROWS_WITH_AS(stream::parseScript("1+2\nhappiness\n", "talk.txt", nullptr),
                         doctest::Contains("talk.txt:2:"), SourceError);
    CHECK_THROWS_WITH_AS(stream::parseScript("12:1.5\n", "talk.txt", nullptr),
                         doctest::Contains("talk.txt:1:4: intensity 1.5 is outside 0..1"),
                         SourceError);
    CHECK_THROWS_WITH_AS(stream::parseScript("# nothing\n\n", "empty.txt", nullptr),
                         "empty.txt: no expressions (only comments and blank lines)", SourceError);
}

TEST_CASE("a script line whose packet would exceed 1 KiB is refused") {
    std::string line;
    for (int au : {1,  2,  4,  5,  6,  7,  9,  10, 11, 12, 13, 14, 15, 16, 17, 18, 20, 21,
                   22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39,
                   41, 42, 43, 44, 45, 46, 51, 52, 53, 54, 55, 56, 57, 58, 61, 62, 63, 64})
        for (const char* side : {"L", "R"}) {
            if (facs::isHeadOrEyePosition(au) && side[0] == 'R') continue;
            line += (line.empty() ? "" : "+") +
                    std::string(facs::isHeadOrEyePosition(au) ? "" : side) + std::to_string(au) +
                    ":0.123457";
        }
    CHECK_THROWS_WITH_AS(stream::parseScript("1\n" + line + "\n", "big.txt", nullptr),
                         doctest::Contains("big.txt:2: the packet would be"), SourceError);
}

TEST_CASE("the six basic expressions source follows Table 4") {
    const StreamSource source = stream::basicExpressionsSource(basicNames());
    REQUIRE(source.frames.size() == 6);
    CHECK(source.frames[0].packet == "{1,2,5,15,16,20,26}");
    CHECK(source.frames[5].packet == "{1,4,15,23}");
    const facs::ExpressionSet partial = facs::ExpressionSet::parse(
        R"({"format": "facsimile.expressions", "version": 1, "expressions": {"fear": "1+2"}})",
        "partial");
    CHECK_THROWS_WITH_AS(stream::basicExpressionsSource(partial), doctest::Contains("'surprise'"),
                         SourceError);
}

TEST_CASE("OpenFace rows become packets: AU_r / 5, clipped, rounded, floored; no face is neutral") {
    // Appended rather than `std::string(kSmallHeader) + "..."`: on that temporary GCC 12 reports
    // a false -Warray-bounds once the test is inlined into a unity batch.
    std::string clip = kSmallHeader;
    clip +=
        "1, 0, 0.000, 0.98, 1, 1.74, 5.80, -0.10, 1\n"
        "2, 0, 0.040, 0.98, 1, 0.24, 1.00, 0.25, 0\n"
        "3, 0, 0.080, 0.10, 0, 3.00, 3.00, 3.00, 1\n";
    const StreamSource source = csv(clip);
    CHECK(source.kind == stream::SourceKind::OpenFace);
    CHECK(source.timed);
    REQUIRE(source.frames.size() == 3);
    CHECK(source.frames[0].packet == "{1:0.348,12}");   // 5.80 clips to 1; -0.10 to 0, left out
    CHECK(source.frames[1].packet == "{12A,26:0.05}");  // 0.048 < the floor; 0.2 is letter A
    CHECK(source.frames[2].packet == "{}");
    CHECK(source.neutral_frames == 1);
    CHECK(source.frames[1].seconds == doctest::Approx(0.04));
    CHECK(source.frames[2].line == 4);
    CHECK(source.durationSeconds() == doctest::Approx(0.08));
}

TEST_CASE("OpenFace columns are found by name, whatever their order and set") {
    // An older layout: no face_id, AUs in another order, no success column.
    const StreamSource source = csv("timestamp,AU26_r,frame,AU04_r\n0.5,2.5,1,1.0\n0.6,0,2,0\n");
    REQUIRE(source.frames.size() == 2);
    CHECK(source.frames[0].packet == "{4A,26:0.5}");
    CHECK(source.frames[0].seconds == 0.0);
    CHECK(source.frames[1].seconds == doctest::Approx(0.1));
    CHECK(source.frames[1].packet == "{}");
}

TEST_CASE("bad OpenFace files are refused with file:line and the reason") {
    CHECK_THROWS_WITH_AS(csv("frame, confidence, AU01_r\n1, 0.9, 1.0\n"),
                         "clip.csv:1: not an OpenFace CSV: the header has no 'timestamp' column",
                         SourceError);
    CHECK_THROWS_WITH_AS(csv("frame, timestamp, success\n1, 0.0, 1\n"),
                         doctest::Contains("no AU intensity columns"), SourceError);
    CHECK_THROWS_WITH_AS(csv(std::string(kSmallHeader) + "1, 0, 0.000, 0.98, 1, 1.0, 1.0, x, 1\n"),
                         "clip.csv:2: column 'AU26_r': 'x' is not a number", SourceError);
    CHECK_THROWS_WITH_AS(
        csv(std::string(kSmallHeader) +
            "1, 0, 0.500, 0.98, 1, 1, 1, 1, 1\n2, 0, 0.400, 0.98, 1, 1, 1, 1, 1\n"),
        doctest::Contains("clip.csv:3: timestamp 0.400 goes back in time"), SourceError);
    CHECK_THROWS_WITH_AS(csv(std::string(kSmallHeader) + "1, 0, 0.000, 0.98, 1, 1.0\n"),
                         "clip.csv:2: 6 fields where the header has 9 (is the file truncated?)",
                         SourceError);
    CHECK_THROWS_WITH_AS(csv(kSmallHeader), "clip.csv: the OpenFace CSV has no frames",
                         SourceError);
}

TEST_CASE("loadSource tells scripts from OpenFace CSV by the header") {
    const TempFile script("script.txt", "# hi\n1+2\n");
    const StreamSource from_script = stream::loadSource(script.path, nullptr);
    CHECK(from_script.kind == stream::SourceKind::Script);
    CHECK(from_script.frames.at(0).packet == "{1,2}");

    const TempFile clip("clip.txt", std::string(kSmallHeader) + "1, 0, 0.0, 0.9, 1, 1, 1, 1, 1\n");
    CHECK(stream::loadSource(clip.path, nullptr).kind == stream::SourceKind::OpenFace);

    const TempFile other_csv("other.csv", "name,value\nx,1\n");
    CHECK_THROWS_WITH_AS(stream::loadSource(other_csv.path, nullptr),
                         doctest::Contains("other.csv:1: not an OpenFace CSV"), SourceError);
    CHECK_THROWS_WITH_AS(stream::loadSource("/no/such/file.txt", nullptr),
                         doctest::Contains("/no/such/file.txt: cannot open"), SourceError);
}

TEST_CASE("the real OpenFace clip: 490 frames over 19.56 s") {
    if (!std::filesystem::exists(fixturePath())) {
        facsimile::test::skip("the OpenFace fixture is not at " + fixturePath().string());
        return;
    }
    const StreamSource source = stream::loadSource(fixturePath(), nullptr);
    CHECK(source.kind == stream::SourceKind::OpenFace);
    REQUIRE(source.frames.size() == 490);
    CHECK(source.durationSeconds() == doctest::Approx(19.56));
    CHECK(source.frames[1].seconds == doctest::Approx(0.04));
    // Frame 1 of the clip, AU_r / 5 with AUs under 0.05 (AU02, AU05, AU09, AU15, AU23, AU25)
    // left out; then its pose and gaze less the clip's medians (worked out from the CSV's columns
    // by hand): pitch +0.041 rad (54), roll -0.311 (56), 31.6 mm further away (58, clipped at
    // 30), eyes 6.1 degrees left (61) and 5.7 down (64).
    CHECK(source.frames[0].packet ==
          "{1:0.1,4:0.124,6:0.208,7:0.37,10:0.186,12:0.348,14:0.446,17:0.202,20:0.094,26:0.074,"
          "45:0.476,54:0.059,56:0.445,58,61:0.202,64:0.189}");
    for (const stream::SourceFrame& frame : source.frames) {
        CHECK(frame.packet.size() <= 1024);
        CHECK(frame.packet.find(' ') == std::string::npos);
    }
    CHECK(source.describe().find("490 frames over 19.56 s (OpenFace CSV, 25.0 fps)") !=
          std::string::npos);
}

TEST_CASE("a truncated copy of the real clip is refused at the cut line") {
    if (!std::filesystem::exists(fixturePath())) {
        facsimile::test::skip("the OpenFace fixture is not at " + fixturePath().string());
        return;
    }
    std::ifstream input(fixturePath(), std::ios::binary);
    std::string text, line;
    for (int i = 0; i < 5 && std::getline(input, line); ++i) text += line + "\n";
    std::getline(input, line);
    text += line.substr(0, line.size() / 2);  // the sixth line, cut half-way, no newline
    const TempFile truncated("truncated.csv", text);
    CHECK_THROWS_WITH_AS(stream::loadSource(truncated.path, nullptr), doctest::Contains(":6: "),
                         SourceError);
    CHECK_THROWS_WITH_AS(
        stream::loadSource(truncated.path, nullptr),
        doctest::Contains("fields where the header has 714 (is the file truncated?)"), SourceError);
}
