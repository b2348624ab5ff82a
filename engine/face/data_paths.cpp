#include "face/data_paths.hpp"

#include <cstdlib>
#include <system_error>

namespace facsimile::face {

namespace {

// The installed data folder, relative to the folder of the executable, or empty when the
// executable is not in an installed layout (a build tree has no share/facsimile beside bin).
std::filesystem::path installedDataDirectory() {
    std::error_code error;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
    if (error) return {};
    const std::filesystem::path data =
        (exe.parent_path() / FACSIMILE_INSTALLED_DATA_FROM_EXE).lexically_normal();
    if (!std::filesystem::is_directory(data, error)) return {};
    return data;
}

}  // namespace

std::filesystem::path dataDirectory() {
    if (const char* env = std::getenv("FACSIMILE_DATA_DIR"); env && *env) return env;
    if (std::filesystem::path installed = installedDataDirectory(); !installed.empty()) {
        return installed;
    }
    return FACSIMILE_DEFAULT_DATA_DIR;
}

}  // namespace facsimile::face
