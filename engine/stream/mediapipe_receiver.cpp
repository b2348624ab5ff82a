#include "stream/mediapipe_receiver.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "stream/mediapipe.hpp"

namespace facsimile::stream {

MediaPipeReceiver::MediaPipeReceiver(int fd, std::string origin, ArkitMapping mapping,
                                     CalibratedFilter filter, IngestLog log)
    : fd_(fd),
      origin_(std::move(origin)),
      mapping_(std::move(mapping)),
      filter_(std::move(filter)),
      log_(std::move(log)),
      feed_(std::make_shared<LiveFeed>(origin_)) {}

MediaPipeReceiver::~MediaPipeReceiver() {
    stop();
    for (int end : stop_pipe_)
        if (end >= 0) ::close(end);
}

void MediaPipeReceiver::start() {
    if (::pipe(stop_pipe_) != 0)
        throw SourceError(origin_ + ": cannot make a pipe: " + std::strerror(errno));
    thread_ = std::thread([this] { run(); });
}

void MediaPipeReceiver::stop() {
    if (stopped_) return;
    stopped_ = true;
    if (thread_.joinable()) {
        const char byte = 0;
        [[maybe_unused]] const ssize_t written = ::write(stop_pipe_[1], &byte, 1);
        thread_.join();
    }
    feed_->finish();
}

std::string MediaPipeReceiver::describe() const {
    return "MediaPipe blendshapes on " + origin_;
}

void MediaPipeReceiver::run() {
    std::string pending;
    bool skipping = false;  // inside a line over the limit: drop up to its end
    char buffer[8192];
    while (true) {
        pollfd watched[2] = {{fd_, POLLIN, 0}, {stop_pipe_[0], POLLIN, 0}};
        if (::poll(watched, 2, -1) < 0) {
            if (errno == EINTR) continue;
            break;
        }
        if (watched[1].revents != 0) return;  // stop(): it finishes the feed
        const ssize_t got = ::read(fd_, buffer, sizeof buffer);
        if (got < 0 && (errno == EINTR || errno == EAGAIN)) continue;
        if (got <= 0) break;  // the end of the input
        pending.append(buffer, static_cast<std::size_t>(got));
        std::size_t start = 0;
        for (std::size_t newline; (newline = pending.find('\n', start)) != std::string::npos;
             start = newline + 1) {
            if (skipping) {
                skipping = false;
                continue;
            }
            takeLine(std::string_view(pending).substr(start, newline - start));
        }
        pending.erase(0, start);
        if (pending.size() > kMaxMediaPipeLineBytes) {
            if (!skipping) takeLine(pending);  // refused: over the limit
            skipping = true;
            pending.clear();
        }
    }
    if (!pending.empty() && !skipping) takeLine(pending);  // a last line without its newline
    if (log_) log_(origin_ + ": end of input after " + std::to_string(line_number_) + " lines");
    feed_->finish();
}

void MediaPipeReceiver::takeLine(std::string_view line) {
    ++line_number_;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) return;
    ++counters_.received;
    MediaPipeFrame frame;
    try {
        frame = decodeMediaPipeLine(line);
    } catch (const MediaPipeError& error) {
        const std::uint64_t count = ++counters_.malformed;
        if (log_ && count <= kMaxLoggedTrackerProblems)
            log_(origin_ + ":" + std::to_string(line_number_) + ": line refused: " + error.what() +
                 (count == kMaxLoggedTrackerProblems ? " (further refused lines are only counted)"
                                                     : ""));
        return;
    }
    if (!frame.face) {
        ++counters_.no_face;
        if (!holding_ && log_) log_(origin_ + ": no face: holding the last face");
        holding_ = true;
        return;
    }
    holding_ = false;
    if (!first_ms_) first_ms_ = frame.timestamp_ms;
    feed_->push(ingestPacket(mediaPipeExpression(frame, mapping_), filter_, log_, origin_),
                (frame.timestamp_ms - *first_ms_) / 1000.0, line_number_);
    ++counters_.faces;
}

}  // namespace facsimile::stream
