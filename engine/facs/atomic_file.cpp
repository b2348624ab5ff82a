#include "facs/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

namespace facsimile::facs {

namespace {

std::string describeErrno(int error) {
    return std::strerror(error);
}

std::mutex fault_mutex;
AtomicWriteFault installed_fault;  ///< guarded by fault_mutex

AtomicWriteFault currentFault() {
    std::lock_guard lock(fault_mutex);
    return installed_fault;
}

/// Makes the containing folder's entry for the renamed file durable. Best effort: some file
/// systems cannot fsync a folder, and the new contents are already in place either way.
void syncFolder(const std::filesystem::path& path) {
    const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    ::fsync(fd);
    ::close(fd);
}

/// Owns the temporary file until it has been renamed into place.
class TemporaryFile {
  public:
    explicit TemporaryFile(std::string name) : name_(std::move(name)) {}
    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;
    ~TemporaryFile() {
        if (fd_ >= 0) ::close(fd_);
        if (!name_.empty()) ::unlink(name_.c_str());
    }

    int fd() const { return fd_; }
    void setFd(int fd) { fd_ = fd; }
    /// Closes the descriptor; returns errno on failure, 0 on success.
    int close() {
        const int result = ::close(fd_);
        fd_ = -1;
        return result == 0 ? 0 : errno;
    }
    /// The file now lives under another name; do not delete it.
    void release() { name_.clear(); }
    const std::string& name() const { return name_; }

  private:
    std::string name_;
    int fd_ = -1;
};

}  // namespace

void writeFileAtomically(const std::filesystem::path& path, std::string_view contents) {
    const std::string target = path.string();
    auto fail = [&](const std::string& what, int error) -> void {
        throw FileWriteError("cannot save " + target + ": " + what + ": " + describeErrno(error));
    };
    if (target.empty()) throw FileWriteError("cannot save: no file name given");

    const AtomicWriteFault fault = currentFault();
    auto injected = [&](AtomicWriteStep step, int fd) { return fault ? fault(step, fd) : 0; };

    std::string pattern = target + ".tmp-XXXXXX";
    std::vector<char> name_buffer(pattern.begin(), pattern.end());
    name_buffer.push_back('\0');
    if (const int error = injected(AtomicWriteStep::Create, -1); error != 0)
        fail("cannot create temporary file " + pattern, error);
    const int fd = ::mkstemp(name_buffer.data());
    if (fd < 0) fail("cannot create temporary file " + pattern, errno);
    TemporaryFile temporary(name_buffer.data());
    temporary.setFd(fd);

    struct stat existing {};
    const mode_t mode = ::stat(target.c_str(), &existing) == 0 && S_ISREG(existing.st_mode)
                            ? (existing.st_mode & 07777)
                            : 0644;
    if (::fchmod(fd, mode) != 0) fail("cannot set permissions of " + temporary.name(), errno);

    if (const int error = injected(AtomicWriteStep::Write, fd); error != 0)
        fail("cannot write " + temporary.name(), error);
    const char* data = contents.data();
    std::size_t remaining = contents.size();
    while (remaining > 0) {
        const ssize_t written = ::write(fd, data, remaining);
        if (written < 0) {
            if (errno == EINTR) continue;
            fail("cannot write " + temporary.name(), errno);
        }
        data += written;
        remaining -= static_cast<std::size_t>(written);
    }
    if (const int error = injected(AtomicWriteStep::Flush, fd); error != 0)
        fail("cannot flush " + temporary.name(), error);
    if (::fsync(fd) != 0) fail("cannot flush " + temporary.name(), errno);
    if (const int error = temporary.close(); error != 0)
        fail("cannot close " + temporary.name(), error);

    std::error_code rename_error;
    if (const int error = injected(AtomicWriteStep::Rename, -1); error != 0)
        rename_error = std::error_code(error, std::generic_category());
    else
        std::filesystem::rename(temporary.name(), path, rename_error);
    if (rename_error)
        throw FileWriteError("cannot save " + target + ": cannot rename " + temporary.name() +
                             " to it: " + rename_error.message());
    temporary.release();
    syncFolder(path);
}

void setAtomicWriteFault(AtomicWriteFault fault) {
    std::lock_guard lock(fault_mutex);
    installed_fault = std::move(fault);
}

}  // namespace facsimile::facs
