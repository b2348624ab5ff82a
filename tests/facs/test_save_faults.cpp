// Saving the AU library when the disk says no: a read-only folder, a full disk, an I/O error at
// any step. Every failure must leave the previous file exactly as it was, leave no temporary
// file behind, and say which file and why.
//
// The tests run as root, which permissions do not stop, so the failures come from where the
// kernel really produces them when it can: a read-only and a 16 KiB tmpfs mounted in a private
// mount namespace of a child process (they vanish with it), and /dev/full, whose writes fail
// with ENOSPC. Where the system allows no namespace, the same errors are injected through
// setAtomicWriteFault, and the test says so.

#include <doctest/doctest.h>
#include <fcntl.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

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

AuLibrary calibratedLibrary() {
    AuLibrary library(facs_test::rigChannels());
    library.record(AuKey(12), {{"Left_Zygomatic_Major", 1.1f}, {"Right_Zygomatic_Major", 1.1f}},
                   "Lip Corner Puller", std::string(4000, 'n'));  // a note to fill a small disk
    library.record(AuKey(26), {{"Jaw", 0.5f}});
    return library;
}

/// The message of the LibraryError that saving throws, or "" when it saved.
std::string saveError(const AuLibrary& library, const fs::path& path) {
    try {
        library.save(path);
    } catch (const LibraryError& error) {
        return error.what();
    }
    return {};
}

/// Removes an injected fault when the test ends, whatever happens.
struct FaultScope {
    explicit FaultScope(AtomicWriteFault fault) { setAtomicWriteFault(std::move(fault)); }
    ~FaultScope() { setAtomicWriteFault({}); }
};

/// Runs `body` in a child process with a private mount namespace, where it may mount file
/// systems that disappear when it exits. Returns nullopt when the system allows no such
/// namespace, else what `body` returned: "" for success, or what went wrong.
std::optional<std::string> inPrivateMounts(const std::function<std::string()>& body) {
    int pipe_fds[2];
    REQUIRE(::pipe(pipe_fds) == 0);
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        ::close(pipe_fds[0]);
        std::string result;
        if (::unshare(CLONE_NEWNS) != 0 ||
            ::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) {
            result = std::string("S") + std::strerror(errno);
        } else {
            try {
                result = "R" + body();
            } catch (const std::exception& error) {
                result = std::string("Runexpected exception: ") + error.what();
            }
        }
        const ssize_t ignored = ::write(pipe_fds[1], result.data(), result.size());
        (void)ignored;
        ::_exit(0);
    }
    ::close(pipe_fds[1]);
    std::string result;
    char chunk[512];
    for (ssize_t n; (n = ::read(pipe_fds[0], chunk, sizeof chunk)) > 0;) result.append(chunk, n);
    ::close(pipe_fds[0]);
    int status = 0;
    ::waitpid(child, &status, 0);
    REQUIRE_MESSAGE(WIFEXITED(status), "the child process died");
    REQUIRE_MESSAGE(!result.empty(), "the child process said nothing");
    if (result[0] == 'S') {
        MESSAGE("no private mount namespace here (" << result.substr(1)
                                                    << "); the fault is injected instead");
        return std::nullopt;
    }
    return result.substr(1);
}

/// "" when saving `library` over the old file at `path` fails with `reason` in the message and
/// leaves the old file and nothing else in its folder (but `others`); otherwise what was wrong.
std::string checkFailedSave(const AuLibrary& library, const fs::path& path,
                            const std::string& old_contents, const std::string& reason,
                            std::vector<std::string> others = {}) {
    const std::string message = saveError(library, path);
    if (message.empty()) return "the save succeeded";
    if (message.find("cannot save " + path.string()) != 0) return "unexpected message: " + message;
    if (message.find(reason) == std::string::npos)
        return "the message does not say '" + reason + "': " + message;
    if (readFile(path) != old_contents) return "the old file changed";
    others.push_back(path.filename().string());
    std::sort(others.begin(), others.end());
    if (folderContents(path.parent_path()) != others) return "a temporary file was left behind";
    return {};
}

}  // namespace

TEST_CASE("saving into a read-only folder leaves the old file intact and says why") {
    TempDir folder;
    const AuLibrary library = calibratedLibrary();

    SUBCASE("a read-only file system (real EROFS, or injected)") {
        const fs::path mount_point = folder.path() / "ro";
        fs::create_directory(mount_point);
        const fs::path target = mount_point / "au_library.json";
        const std::optional<std::string> real = inPrivateMounts([&]() -> std::string {
            if (::mount("tmpfs", mount_point.c_str(), "tmpfs", 0, "size=64k") != 0)
                return std::string("cannot mount tmpfs: ") + std::strerror(errno);
            writeFile(target, "old library");
            if (::mount(nullptr, mount_point.c_str(), nullptr, MS_REMOUNT | MS_RDONLY, nullptr) !=
                0)
                return std::string("cannot remount read-only: ") + std::strerror(errno);
            return checkFailedSave(library, target, "old library", "Read-only file system");
        });
        if (real) {
            CHECK_MESSAGE(real->empty(), *real);
        } else {
            writeFile(target, "old library");
            const FaultScope fault([](AtomicWriteStep step, int) {
                return step == AtomicWriteStep::Create ? EROFS : 0;
            });
            CHECK(checkFailedSave(library, target, "old library", "Read-only file system") == "");
        }
    }
    SUBCASE("a folder without write permission") {
        const fs::path target = folder.path() / "au_library.json";
        writeFile(target, "old library");
        fs::permissions(folder.path(), fs::perms::owner_read | fs::perms::owner_exec);
        if (::geteuid() == 0) {
            // Root writes anyway; what an ordinary user would get is EACCES at the first step.
            MESSAGE("running as root: the permission error is injected");
            const FaultScope fault([](AtomicWriteStep step, int) {
                return step == AtomicWriteStep::Create ? EACCES : 0;
            });
            CHECK(checkFailedSave(library, target, "old library", "Permission denied") == "");
        } else {
            CHECK(checkFailedSave(library, target, "old library", "Permission denied") == "");
        }
    }
}

TEST_CASE("saving onto a full disk leaves the old file intact and says why") {
    TempDir folder;
    const AuLibrary library = calibratedLibrary();

    SUBCASE("writes that the kernel refuses with ENOSPC (/dev/full)") {
        const fs::path target = folder.path() / "au_library.json";
        writeFile(target, "old library");
        const FaultScope fault([](AtomicWriteStep step, int fd) {
            if (step != AtomicWriteStep::Write) return 0;
            const int full = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
            if (full < 0 || ::dup2(full, fd) < 0) return errno;
            ::close(full);
            return 0;
        });
        CHECK(checkFailedSave(library, target, "old library", "No space left on device") == "");
    }
    SUBCASE("a 16 KiB file system filled up (real, or skipped without a namespace)") {
        const fs::path mount_point = folder.path() / "small";
        fs::create_directory(mount_point);
        const fs::path target = mount_point / "au_library.json";
        const std::optional<std::string> real = inPrivateMounts([&]() -> std::string {
            if (::mount("tmpfs", mount_point.c_str(), "tmpfs", 0, "size=16k") != 0)
                return std::string("cannot mount tmpfs: ") + std::strerror(errno);
            writeFile(target, "old library");
            // Fill what is left, then the library's 4 KiB cannot fit.
            std::ofstream filler(mount_point / "filler", std::ios::binary);
            const std::string block(1024, 'x');
            while (filler.write(block.data(), block.size()) && filler.flush()) {
            }
            filler.close();
            return checkFailedSave(library, target, "old library", "No space left on device",
                                   {"filler"});
        });
        if (real) CHECK_MESSAGE(real->empty(), *real);
    }
    SUBCASE("the disk fills at the flush, or fails at the rename (injected)") {
        const fs::path target = folder.path() / "au_library.json";
        writeFile(target, "old library");
        for (const auto& [step, error, reason] :
             {std::tuple{AtomicWriteStep::Flush, ENOSPC, "cannot flush"},
              std::tuple{AtomicWriteStep::Flush, EIO, "Input/output error"},
              std::tuple{AtomicWriteStep::Rename, EXDEV, "cannot rename"}}) {
            const char* const failure = reason;  // clang 14 cannot capture a structured binding
            CAPTURE(failure);
            const FaultScope fault([step = step, error = error](AtomicWriteStep at, int) {
                return at == step ? error : 0;
            });
            CHECK(checkFailedSave(library, target, "old library", reason) == "");
        }
    }
    // With the fault gone, the same save works and replaces the file.
    const fs::path target = folder.path() / "au_library.json";
    writeFile(target, "old library");
    CHECK(saveError(library, target) == "");
    CHECK(AuLibrary::load(target, facs_test::rigChannels()) == library);
}
