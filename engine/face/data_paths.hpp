#pragma once
// Where the shipped data lives, first match wins:
//  1. $FACSIMILE_DATA_DIR when set and not empty (a user's own data, the tests' fixtures);
//  2. beside the running executable as installed: <prefix>/bin/facsimile finds
//     <prefix>/share/facsimile (the relative path comes from the install layout at configure
//     time), so an installed copy runs from any folder with no source tree;
//  3. the source tree's data/ the build was configured with (a build tree's binaries).
// Reads the environment and /proc/self/exe on each call; safe from any thread.

#include <filesystem>

namespace facsimile::face {

std::filesystem::path dataDirectory();

}  // namespace facsimile::face
