#include "face/data_paths.hpp"

#include <cstdlib>

namespace facsimile::face {

std::filesystem::path dataDirectory() {
    if (const char* env = std::getenv("FACSIMILE_DATA_DIR"); env && *env) return env;
    return FACSIMILE_DEFAULT_DATA_DIR;
}

}  // namespace facsimile::face
