#pragma once
// Where the shipped data lives: $FACSIMILE_DATA_DIR when set, else the folder the build was
// configured with.

#include <filesystem>

namespace facsimile::face {

std::filesystem::path dataDirectory();

}  // namespace facsimile::face
