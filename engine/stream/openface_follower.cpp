#include "stream/openface_follower.hpp"

#include <sys/stat.h>

#include <fstream>
#include <optional>

#include "stream/openface.hpp"

namespace facsimile::stream {

/// Bytes compared at each look to notice a rewrite: more than any one OpenFace value.
constexpr std::size_t kTailBytes = 64;

struct OpenFaceFollower::Reading {
    explicit Reading(double baseline_seconds) : baseline(baseline_seconds) {}

    bool announced_waiting = false;
    std::optional<ino_t> inode;
    std::uintmax_t offset = 0;  ///< bytes taken from the file so far
    std::string pending;        ///< the last line, until its newline arrives
    std::string tail;           ///< the last bytes taken, to tell a rewrite that regrew already
    int line_number = 0;
    std::optional<OpenFaceRowReader> reader;
    RunningBaseline baseline;
};

OpenFaceFollower::OpenFaceFollower(std::filesystem::path path, OpenFaceOptions options,
                                   IngestLog log)
    : path_(std::move(path)),
      origin_(path_.string()),
      options_(options),
      log_(std::move(log)),
      feed_(std::make_shared<LiveFeed>(origin_)) {
    // A live feed cannot know the whole clip: its baseline is the opening window's.
    if (options_.baseline == BaselineMode::Median) options_.baseline = BaselineMode::Start;
    reading_ = std::make_unique<Reading>(options_.baseline_seconds);
}

OpenFaceFollower::~OpenFaceFollower() {
    stop();
}

void OpenFaceFollower::start() {
    thread_ = std::thread([this] { run(); });
}

void OpenFaceFollower::stop() {
    if (stopped_) return;
    stopped_ = true;
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    wakeup_.notify_all();
    if (thread_.joinable()) thread_.join();
    feed_->finish();
}

std::string OpenFaceFollower::describe() const {
    return "OpenFace CSV " + origin_ + ", followed as it is written";
}

void OpenFaceFollower::run() {
    while (poll()) {
        std::unique_lock lock(mutex_);
        if (wakeup_.wait_for(lock, kFollowCheckInterval, [this] { return stopping_; })) return;
    }
    feed_->finish();
}

bool OpenFaceFollower::poll() {
    Reading& r = *reading_;
    struct stat info {};
    if (::stat(origin_.c_str(), &info) != 0) {
        if (r.inode) {  // it was there: removed, as before a rewrite
            rewrite_seen_ = true;
            if (log_) log_(origin_ + ": the file went away: the stream ends here");
            return false;
        }
        if (!r.announced_waiting && log_) log_(origin_ + ": waiting for OpenFace to create it");
        r.announced_waiting = true;
        return true;
    }
    const auto size = static_cast<std::uintmax_t>(info.st_size);
    std::ifstream file(path_, std::ios::binary);
    if (!file) return true;  // gone between stat and open: the next look tells
    // A rewrite may have regrown past where we were within one look: the bytes we took last
    // would then differ.
    bool same_bytes = true;
    if (size >= r.offset && !r.tail.empty()) {
        std::string again(r.tail.size(), '\0');
        file.seekg(static_cast<std::streamoff>(r.offset - r.tail.size()));
        file.read(again.data(), static_cast<std::streamsize>(again.size()));
        same_bytes = file && again == r.tail;
    }
    if ((r.inode && *r.inode != info.st_ino) || size < r.offset || !same_bytes) {
        // OpenFace's end-of-run pass truncates the file and writes every row again.
        rewrite_seen_ = true;
        if (log_)
            log_(origin_ + ": rewritten from the start (OpenFace's end-of-run pass) after " +
                 std::to_string(counters_.faces) +
                 " frames: the stream ends here rather than "
                 "play the clip twice");
        return false;
    }
    r.inode = info.st_ino;
    if (size == r.offset) return true;
    file.clear();
    file.seekg(static_cast<std::streamoff>(r.offset));
    std::string chunk(static_cast<std::size_t>(size - r.offset), '\0');
    file.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    chunk.resize(static_cast<std::size_t>(file.gcount()));
    r.offset += chunk.size();
    r.tail = (r.tail + chunk)
                 .substr((r.tail.size() + chunk.size()) > kTailBytes
                             ? r.tail.size() + chunk.size() - kTailBytes
                             : 0);
    r.pending += chunk;
    std::size_t start = 0;
    for (std::size_t newline; (newline = r.pending.find('\n', start)) != std::string::npos;
         start = newline + 1)
        takeLine(std::string_view(r.pending).substr(start, newline - start));
    r.pending.erase(0, start);
    return true;
}

void OpenFaceFollower::takeLine(std::string_view line) {
    Reading& r = *reading_;
    ++r.line_number;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) return;
    ++counters_.received;
    try {
        if (!r.reader) {
            r.reader.emplace(line, r.line_number, origin_);
            if (log_) log_(origin_ + ": header read; following its rows");
            return;
        }
        const std::optional<OpenFaceRow> row = r.reader->read(line, r.line_number);
        if (!row) return;
        if (!row->face_found) ++counters_.no_face;
        const HeadAndGaze baseline =
            options_.baseline == BaselineMode::None ? HeadAndGaze{} : r.baseline.update(*row);
        SourceFrame frame = openFaceFrame(*row, baseline, options_, origin_);
        feed_->push(std::move(frame.packet), row->seconds, row->line);
        ++counters_.faces;
    } catch (const SourceError& error) {
        const std::uint64_t count = ++counters_.malformed;
        if (log_ && count <= kMaxLoggedTrackerProblems)
            log_(
                std::string(error.what()) + "; row skipped" +
                (count == kMaxLoggedTrackerProblems ? " (further bad rows are only counted)" : ""));
    }
}

}  // namespace facsimile::stream
