#pragma once
// Replacing a file so that readers see either the old or the new contents, never a mix.

#include <filesystem>
#include <functional>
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

/// The steps of writeFileAtomically, in order.
enum class AtomicWriteStep { Create, Write, Flush, Rename };

/// A test seam for failures that permissions cannot provoke when the tests run as root: called
/// before each step with the temporary file's descriptor (-1 before Create). It returns 0 to let
/// the step run, or an errno value to make the step fail as if the system had returned it
/// (EROFS, ENOSPC, EIO). Before Write it may also dup2() another file over the descriptor, such
/// as /dev/full, whose writes fail with the kernel's own ENOSPC.
using AtomicWriteFault = std::function<int(AtomicWriteStep step, int descriptor)>;

/// Installs `fault` for every later writeFileAtomically call in the process; an empty function
/// removes it. Tests only.
void setAtomicWriteFault(AtomicWriteFault fault);

}  // namespace facsimile::facs
