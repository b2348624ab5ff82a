#include <doctest/doctest.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "facs/atomic_file.hpp"
#include "facs/library.hpp"
#include "temp_files.hpp"

using namespace facsimile::facs;
using facs_test::folderContents;
using facs_test::readFile;
using facs_test::TempDir;
using facs_test::writeFile;
namespace fs = std::filesystem;

namespace facs_test {
ChannelSet rigChannels();
}

namespace {

std::string withUnits(const std::string& units) {
    return R"({"format": "facsimile.au-library", "version": 1, "units": {)" + units + "}}";
}

const char* const kSmile = R"("12": {"name": "Lip Corner Puller",
    "muscles": {"Left_Zygomatic_Major": 1.1, "Right_Zygomatic_Major": 1.1}})";

/// The message of the LibraryError that parsing `text` throws.
std::string loadError(const std::string& text) {
    try {
        AuLibrary::parse(text, "au_library.json", facs_test::rigChannels());
    } catch (const LibraryError& error) {
        return error.what();
    }
    FAIL("expected a LibraryError");
    return {};
}

}  // namespace

TEST_CASE("a library file parses into entries by AU key") {
    const AuLibrary library = AuLibrary::parse(
        withUnits(std::string(kSmile) + R"(, "1+4": {"muscles": {"Left_Frontalis_Inner": 0.5}},
                   "26": {"muscles": {"Jaw": 0.7, "Mentalis": 0}}, "1": {"muscles": {}})"),
        "au_library.json", facs_test::rigChannels());
    REQUIRE(library.size() == 4);
    const AuEntry* smile = library.find(12);
    REQUIRE(smile);
    CHECK(smile->name == "Lip Corner Puller");
    CHECK(smile->muscles.at("Left_Zygomatic_Major") == 1.1f);
    CHECK(smile->muscles.size() == 2);
    CHECK(library.find(AuKey({1, 4}))->name.empty());
    CHECK(library.find(26)->muscles.count("Mentalis") == 0);  // zeros are not stored
    CHECK(library.find(1)->muscles.empty());
    CHECK(library.find(2) == nullptr);
    CHECK(library.find(3) == nullptr);
    CHECK(library.combinations() == std::vector<AuKey>{AuKey({1, 4})});
}

TEST_CASE("library entries list numerically, combinations after their first part") {
    AuLibrary library(facs_test::rigChannels());
    for (const char* key : {"26", "1+4", "2", "12", "1", "1+2+4", "1+2", "9", "64"})
        library.record(*AuKey::parse(key), {{"Jaw", 0.5f}});
    std::vector<std::string> order;
    for (const AuEntry* entry : library.list()) order.push_back(entry->key.toString());
    CHECK(order ==
          std::vector<std::string>{"1", "1+2", "1+2+4", "1+4", "2", "9", "12", "26", "64"});
}

TEST_CASE("record adds or replaces, remove deletes, invalid activations leave the library alone") {
    AuLibrary library(facs_test::rigChannels());
    library.record(AuKey(12), {{"Left_Zygomatic_Major", 1.0f}, {"Jaw", 0.0f}});
    CHECK(library.find(12)->muscles ==
          std::map<std::string, float>{{"Left_Zygomatic_Major", 1.0f}});
    library.record(AuKey(12), {{"Right_Zygomatic_Major", 0.9f}}, "smile");
    CHECK(library.size() == 1);
    CHECK(library.find(12)->name == "smile");
    CHECK(library.find(12)->muscles ==
          std::map<std::string, float>{{"Right_Zygomatic_Major", 0.9f}});

    const AuLibrary before = library;
    CHECK_THROWS_WITH_AS(library.record(AuKey(12), {{"Nose", 1.0f}}),
                         "AU 12: Nose: not a channel of this rig", LibraryError);
    CHECK_THROWS_WITH_AS(library.record(AuKey(12), {{"Jaw", 1.5f}}),
                         "AU 12: Jaw: 1.5 is outside 0..1", LibraryError);
    CHECK_THROWS_AS(library.record(AuKey(12), {{"Jaw", std::numeric_limits<float>::quiet_NaN()}}),
                    LibraryError);
    CHECK_THROWS_AS(library.record(AuKey(), {{"Jaw", 0.5f}}), LibraryError);
    CHECK(library == before);

    CHECK(library.remove(AuKey(12)));
    CHECK_FALSE(library.remove(AuKey(12)));
    CHECK(library.empty());
}

TEST_CASE("library load errors name the file, the AU key and the field") {
    struct Case {
        std::string text;
        std::string message;
    };
    const std::string header = R"({"format": "facsimile.au-library", "version": 1, )";
    const Case cases[] = {
        {withUnits(R"("12": {"muscles": {"Left_Zygomatic_Major": 7.0}})"),
         "au_library.json: units.\"12\".muscles.\"Left_Zygomatic_Major\": 7.0 is outside 0..2"},
        {withUnits(R"("12": {"muscles": {"Left_Zygomatic_Major": 1e30}})"),
         "au_library.json: units.\"12\".muscles.\"Left_Zygomatic_Major\": 1e+30 is outside 0..2"},
        {withUnits(R"("12": {"muscles": {"Left_Zygomatic_Major": -0.1}})"),
         "au_library.json: units.\"12\".muscles.\"Left_Zygomatic_Major\": -0.1 is outside 0..2"},
        {withUnits(R"("12": {"muscles": {"Left_Zygomatic_Minor": 1.0}})"),
         "au_library.json: units.\"12\".muscles.\"Left_Zygomatic_Minor\": not a channel of this "
         "rig"},
        {withUnits(R"("12": {"muscles": {"Left_Zygomatic_Major": "1.0"}})"),
         "au_library.json: units.\"12\".muscles.\"Left_Zygomatic_Major\": expected a number, got "
         "string \"1.0\""},
        {withUnits(R"("12": {"muscles": {"Jaw": true}})"),
         "au_library.json: units.\"12\".muscles.\"Jaw\": expected a number, got boolean true"},
        {withUnits(R"("12": {"muscles": [1, 2]})"),
         "au_library.json: units.\"12\".muscles: expected an object, got an array"},
        {withUnits(R"("12": {"name": "x"})"), "au_library.json: units.\"12\".muscles: missing"},
        {withUnits(R"("12": {"name": 12, "muscles": {}})"),
         "au_library.json: units.\"12\".name: expected a string, got 12"},
        {withUnits(R"("12": {"musles": {}})"),
         "au_library.json: units.\"12\".\"musles\": unknown field (expected \"name\", \"note\", "
         "\"muscles\")"},
        {withUnits(R"("12": 1.1)"), "au_library.json: units.\"12\": expected an object, got 1.1"},
        {withUnits(R"("3": {"muscles": {}})"),
         "au_library.json: units.\"3\": AU 3 is not a FACS code"},
        {withUnits(R"("65": {"muscles": {}})"),
         "au_library.json: units.\"65\": AU 65 is not a FACS code"},
        {withUnits(R"("4+1": {"muscles": {}})"),
         "au_library.json: units.\"4+1\": combination parts must be in ascending order (write "
         "\"1+4\")"},
        {withUnits(R"("1+3": {"muscles": {}})"),
         "au_library.json: units.\"1+3\": AU 3 is not a FACS code"},
        {withUnits(R"("smile": {"muscles": {}})"),
         "au_library.json: units.\"smile\": \"smile\" is not an AU number or a combination like "
         "1+4"},
        {withUnits(R"("12": {"muscles": {}}, "12": {"muscles": {}})"),
         "au_library.json: key \"12\" appears twice"},
        {header + R"("units": []})", "au_library.json: units: expected an object, got an array"},
        {R"({"format": "facsimile.au-library", "version": 1})", "au_library.json: units: missing"},
        {R"({"version": 1, "units": {}})",
         "au_library.json: format: missing (expected \"facsimile.au-library\")"},
        {R"({"format": "facsimile.expressions", "version": 1, "units": {}})",
         "au_library.json: format: \"facsimile.expressions\" is not \"facsimile.au-library\""},
        {R"({"format": "facsimile.au-library", "version": 2, "units": {}})",
         "au_library.json: version 2 was written by a newer facsimile (this one reads version 1)"},
        {R"({"format": "facsimile.au-library", "version": "1", "units": {}})",
         "au_library.json: version: expected an integer, got string \"1\""},
        {R"({"format": "facsimile.au-library", "units": {}})", "au_library.json: version: missing"},
        {"[1, 2]", "au_library.json: expected a JSON object at the top level, got an array"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.text);
        CHECK(loadError(c.text) == c.message);
    }
}

TEST_CASE("a truncated or malformed library file reports the byte position") {
    const std::string full = withUnits(kSmile);
    // Cut the file where a write interrupted mid-way would: after an opening brace.
    const std::string truncated = full.substr(0, full.find("\"Left_Zygomatic_Major\""));
    const std::string message = loadError(truncated);
    CHECK(message.find("au_library.json: invalid JSON at byte " +
                       std::to_string(truncated.size() + 1)) == 0);
    CHECK(message.find("unexpected end of input") != std::string::npos);

    CHECK(loadError(R"({"format": "facsimile.au-library" "version": 1})")
              .find("au_library.json: invalid JSON at byte 43:") == 0);  // end of the stray token
    CHECK(loadError("").find("au_library.json: invalid JSON at byte 1:") == 0);
    // A number too large for a double is not silently turned into infinity.
    CHECK(loadError(withUnits(R"("12": {"muscles": {"Jaw": 1e400}})"))
              .find("au_library.json: invalid JSON: ") == 0);
}

TEST_CASE("a failed load leaves the caller's library unchanged") {
    AuLibrary library = AuLibrary::parse(withUnits(kSmile), "good.json", facs_test::rigChannels());
    const AuLibrary before = library;
    CHECK_THROWS_AS(library = AuLibrary::parse(withUnits(R"("12": {"muscles": {"Jaw": 9}})"),
                                               "bad.json", facs_test::rigChannels()),
                    LibraryError);
    CHECK(library == before);
}

TEST_CASE("save writes sorted, rounded, pretty JSON that loads back") {
    TempDir folder;
    AuLibrary library(facs_test::rigChannels());
    library.record(AuKey(26), {{"Jaw", 0.123456f}});
    library.record(AuKey({1, 2}), {{"Left_Frontalis_Inner", 0.3f}, {"Left_Frontalis_Outer", 0.7f}},
                   "", "calibrated by eye");
    library.record(AuKey(12), {{"Right_Zygomatic_Major", 1.1f}, {"Left_Zygomatic_Major", 1.1f}},
                   "Lip Corner Puller");
    library.record(AuKey(2), {{"Left_Frontalis_Outer", 0.00001f}});
    const fs::path path = folder.path() / "au_library.json";
    library.save(path);

    const std::string expected = R"({
  "format": "facsimile.au-library",
  "version": 1,
  "units": {
    "1+2": {
      "note": "calibrated by eye",
      "muscles": {
        "Left_Frontalis_Inner": 0.3,
        "Left_Frontalis_Outer": 0.7
      }
    },
    "2": {
      "muscles": {}
    },
    "12": {
      "name": "Lip Corner Puller",
      "muscles": {
        "Left_Zygomatic_Major": 1.1,
        "Right_Zygomatic_Major": 1.1
      }
    },
    "26": {
      "muscles": {
        "Jaw": 0.1235
      }
    }
  }
}
)";
    CHECK(readFile(path) == expected);
    CHECK(folderContents(folder.path()) == std::vector<std::string>{"au_library.json"});

    const AuLibrary loaded = AuLibrary::load(path, facs_test::rigChannels());
    CHECK(loaded.size() == 4);
    CHECK(loaded.find(26)->muscles.at("Jaw") == 0.1235f);
    CHECK(loaded.find(AuKey({1, 2}))->note == "calibrated by eye");
    CHECK(loaded.find(12)->muscles == library.find(12)->muscles);
    // Saving what was loaded changes nothing: diffs stay clean.
    loaded.save(path);
    CHECK(readFile(path) == expected);
}

TEST_CASE("save replaces the old file, keeping its permissions") {
    TempDir folder;
    const fs::path path = folder.path() / "au_library.json";
    writeFile(path, "old contents");
    ::chmod(path.c_str(), 0640);
    AuLibrary library(facs_test::rigChannels());
    library.record(AuKey(12), {{"Jaw", 0.5f}});
    library.save(path);
    CHECK(AuLibrary::load(path, facs_test::rigChannels()) == library);
    struct stat info {};
    REQUIRE(::stat(path.c_str(), &info) == 0);
    CHECK((info.st_mode & 0777) == 0640);
    CHECK(folderContents(folder.path()) == std::vector<std::string>{"au_library.json"});
}

TEST_CASE("a failed save leaves the old file and no temporary file") {
    TempDir folder;
    AuLibrary library(facs_test::rigChannels());
    library.record(AuKey(12), {{"Jaw", 0.5f}});

    SUBCASE("the target is a directory") {
        const fs::path target = folder.path() / "au_library.json";
        fs::create_directory(target);
        writeFile(target / "keep.txt", "kept");
        try {
            library.save(target);
            FAIL("save into a directory succeeded");
        } catch (const LibraryError& error) {
            const std::string message = error.what();
            CHECK(message.find("cannot save " + target.string()) == 0);
            CHECK(message.find("cannot rename") != std::string::npos);
            CHECK(message.find("directory") != std::string::npos);
        }
        CHECK(fs::is_directory(target));
        CHECK(readFile(target / "keep.txt") == "kept");
        CHECK(folderContents(folder.path()) == std::vector<std::string>{"au_library.json"});
    }
    SUBCASE("the parent folder is a regular file") {
        const fs::path not_a_folder = folder.path() / "plain";
        writeFile(not_a_folder, "plain file");
        const fs::path target = not_a_folder / "au_library.json";
        try {
            library.save(target);
            FAIL("save below a regular file succeeded");
        } catch (const LibraryError& error) {
            const std::string message = error.what();
            CHECK(message.find("cannot save " + target.string()) == 0);
            CHECK(message.find("cannot create temporary file") != std::string::npos);
            CHECK(message.find("Not a directory") != std::string::npos);
        }
        CHECK(readFile(not_a_folder) == "plain file");
        CHECK(folderContents(folder.path()) == std::vector<std::string>{"plain"});
    }
}

TEST_CASE("loading a missing or unreadable path names it") {
    TempDir folder;
    const fs::path missing = folder.path() / "missing.json";
    CHECK_THROWS_WITH_AS(AuLibrary::load(missing, facs_test::rigChannels()),
                         (missing.string() + ": cannot open: No such file or directory").c_str(),
                         LibraryError);
    CHECK_THROWS_WITH_AS(AuLibrary::load(folder.path(), facs_test::rigChannels()),
                         (folder.path().string() + ": cannot read: Is a directory").c_str(),
                         LibraryError);
}

TEST_CASE("writeFileAtomically refuses an empty path") {
    CHECK_THROWS_AS(writeFileAtomically("", "x"), FileWriteError);
}
