#pragma once
// Parsing of command-line values shared by several subcommands. Each throws CommandError with
// a message naming the value and what is wrong with it.

#include <string>
#include <utility>
#include <vector>

namespace facsimile::app {

struct ImageSize {
    int width = 1024;
    int height = 768;
};

/// "1024x768" -> {1024, 768}; each side 16..8192.
ImageSize parseImageSize(const std::string& text);

/// "Left_Zygomatic_Major=1.2, Jaw=0.4" -> name/value pairs (names are checked later by the rig).
std::vector<std::pair<std::string, float>> parseMuscleList(const std::string& text);

}  // namespace facsimile::app
