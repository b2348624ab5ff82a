#include "stream/session_journal.hpp"

#include <algorithm>
#include <atomic>

namespace facsimile::stream {

std::string_view connectionStateName(ConnectionState state) {
    switch (state) {
        case ConnectionState::Idle:
            return "idle";
        case ConnectionState::Connecting:
            return "connecting";
        case ConnectionState::Streaming:
            return "streaming";
        case ConnectionState::Ended:
            return "ended";
        case ConnectionState::Stopped:
            return "stopped";
        case ConnectionState::Failed:
            return "failed";
    }
    return "idle";
}

bool isTerminal(ConnectionState state) {
    return state == ConnectionState::Ended || state == ConnectionState::Stopped ||
           state == ConnectionState::Failed;
}

double SessionJournal::State::now() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
}

void SessionJournal::State::log(LogDirection direction, LogKind kind, std::string text) {
    log_.push_back({now(), direction, kind, std::move(text)});
    if (log_.size() > kLogCapacity) {
        log_.pop_front();
        ++log_first_;
    }
}

void SessionJournal::State::recordFill(std::size_t playout_fill) {
    const double at = now();
    if (!fills_.empty() && at - fills_.back().seconds < kFillSampleSeconds) {
        fills_.back().receiver_fill = receiver_fill;
        fills_.back().playout_fill = playout_fill;
    } else {
        fills_.push_back({at, receiver_fill, playout_fill});
    }
    while (!fills_.empty() &&
           (fills_.size() > kMaxFillSamples || fills_.front().seconds < at - kHistorySeconds)) {
        fills_.pop_front();
        ++fill_first_;
    }
}

void SessionJournal::State::recordFlow(bool pause) {
    const double at = now();
    flows_.push_back({at, pause, receiver_fill});
    while (!flows_.empty() &&
           (flows_.size() > kMaxFlowEvents || flows_.front().seconds < at - kHistorySeconds)) {
        flows_.pop_front();
        ++flow_first_;
    }
}

namespace {
std::atomic<std::uint64_t> g_next_journal{1};
}  // namespace

SessionJournal::SessionJournal() : id_(g_next_journal.fetch_add(1)) {
    state_.epoch_ = std::chrono::steady_clock::now();
}

std::uint64_t SessionJournal::version() const {
    std::lock_guard lock(mutex_);
    return version_;
}

std::uint64_t SessionJournal::waitForChange(std::uint64_t seen_version,
                                            std::chrono::milliseconds timeout) const {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, timeout, [&] { return version_ != seen_version; });
    return version_;
}

double SessionJournal::secondsSinceHeardLocked() const {
    if (state_.last_heard == std::chrono::steady_clock::time_point{}) return 0.0;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - state_.last_heard)
        .count();
}

namespace {

/// Makes `copy` (entries numbered from `copy_first`) equal to `source` (numbered from
/// `source_first`), copying only the entries it lacks; with `last_mutable` the last entry `copy`
/// has is copied again, since the source may have changed it in place.
template <class Entry>
void catchUp(std::deque<Entry>& copy, std::uint64_t& copy_first, const std::deque<Entry>& source,
             std::uint64_t source_first, bool last_mutable) {
    std::uint64_t copy_end = copy_first + copy.size();
    const std::uint64_t source_end = source_first + source.size();
    // A copy from another session, or one the source has moved past entirely: start again.
    if (copy_end > source_end || copy_end < source_first || copy_first > source_first) {
        copy.clear();
        copy_first = source_first;
        copy_end = source_first;
    }
    while (copy_first < source_first && !copy.empty()) {
        copy.pop_front();
        ++copy_first;
    }
    if (copy.empty()) copy_first = source_first;
    if (last_mutable && !copy.empty()) {
        copy.pop_back();
        --copy_end;
    }
    for (std::uint64_t n = copy_end; n < source_end; ++n)
        copy.push_back(source[static_cast<std::size_t>(n - source_first)]);
}

}  // namespace

void SessionJournal::copyLocked(PlayerSnapshot& into) const {
    const State& s = state_;
    into.version = version_;
    into.connection = s.connection;
    into.last_error = s.last_error;
    into.stream_mode = s.stream_mode;
    into.receiver_fill = s.receiver_fill;
    into.paused_by_flow_control = s.paused_by_flow_control;
    into.current_frame_state = s.current_frame_state;
    into.interpolation_progress = s.progress;
    into.current_key_frame = s.key_frame;
    into.current_refined = s.refined;
    into.counters = s.counters;
    if (into.stats_version != s.stats_version_ ||
        into.expressions.size() != s.stats.rows().size()) {
        into.expressions = s.stats.rows();
        into.stats_version = s.stats_version_;
    }
    catchUp(into.log, into.log_dropped, s.log_, s.log_first_, false);
    catchUp(into.fill_history, into.fill_first, s.fills_, s.fill_first_, true);
    catchUp(into.flow_events, into.flow_first, s.flows_, s.flow_first_, false);
}

}  // namespace facsimile::stream
