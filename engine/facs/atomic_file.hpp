#pragma once
// Replacing a file so that readers see either the old or the new contents, never a mix.

#include <filesystem>
#include <stdexcept>
#include <string_view>

namespace facsimile::facs {

class FileWriteError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// Writes `contents` to a new temporary file `<path>.tmp-XXXXXX` in the same folder, flushes it
/// to disk, closes it, then renames it over `path`. On any failure the temporary file is removed,
/// an existing file at `path` is left untouched, and FileWriteError says which file and why
/// (from errno). A new file gets mode 0644; a replaced file keeps its mode.
void writeFileAtomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace facsimile::facs
