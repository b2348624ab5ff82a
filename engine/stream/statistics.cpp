#include "stream/statistics.hpp"

#include <cstdio>

namespace facsimile::stream {
namespace {

std::string csvField(const std::string& text) {
    if (text.find_first_of(",\"\n") == std::string::npos) return text;
    std::string quoted = "\"";
    for (char c : text) {
        if (c == '"') quoted += '"';
        quoted += c;
    }
    return quoted + "\"";
}

std::string number(double value, const char* format) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, format, value);
    return buffer;
}

}  // namespace

double ExpressionStats::bytesPerPacket() const {
    return received ? static_cast<double>(bytes_received) / static_cast<double>(received) : 0.0;
}

double ExpressionStats::meanReceiveSeconds() const {
    return received ? receive_seconds / static_cast<double>(received) : 0.0;
}

double ExpressionStats::meanPlaybackSeconds() const {
    return played ? playback_seconds / static_cast<double>(played) : 0.0;
}

double ExpressionStats::bandwidthBitsPerSecond() const {
    return playback_seconds > 0.0 ? 8.0 * static_cast<double>(bytes_played) / playback_seconds
                                  : 0.0;
}

double bandwidthPercent(double bits_per_second, double link_bits_per_second) {
    return link_bits_per_second > 0.0 ? 100.0 * bits_per_second / link_bits_per_second : 0.0;
}

ExpressionStats& StatisticsTable::row(const std::string& expression, const std::string& name) {
    auto found = index_.find(expression);
    if (found == index_.end()) {
        const bool full = rows_.size() >= kMaxRows;
        const std::string key = full ? kOtherRow : expression;
        found = index_.find(key);
        if (found == index_.end()) {
            ExpressionStats stats;
            stats.expression = key;
            if (!full) stats.name = name;
            rows_.push_back(std::move(stats));
            found = index_.emplace(key, rows_.size() - 1).first;
        }
    }
    return rows_[found->second];
}

void StatisticsTable::recordReceived(const std::string& expression, const std::string& name,
                                     std::size_t bytes, double receive_seconds) {
    ExpressionStats& stats = row(expression, name);
    ++stats.received;
    stats.bytes_received += bytes;
    stats.receive_seconds += receive_seconds;
}

void StatisticsTable::recordPlayed(const std::string& expression, const std::string& name,
                                   std::size_t bytes, double playback_seconds) {
    ExpressionStats& stats = row(expression, name);
    ++stats.played;
    stats.bytes_played += bytes;
    stats.playback_seconds += playback_seconds;
}

std::string statisticsCsv(const std::vector<ExpressionStats>& rows, double link_bits_per_second) {
    std::string csv =
        "expression,name,received,played,bytes_per_packet,mean_receive_s,mean_playback_s,"
        "bandwidth_bps,bandwidth_percent\n";
    for (const ExpressionStats& row : rows) {
        const double bps = row.bandwidthBitsPerSecond();
        csv += csvField(row.expression) + "," + csvField(row.name) + "," +
               std::to_string(row.received) + "," + std::to_string(row.played) + "," +
               number(row.bytesPerPacket(), "%.2f") + "," +
               number(row.meanReceiveSeconds(), "%.6f") + "," +
               number(row.meanPlaybackSeconds(), "%.6f") + "," + number(bps, "%.2f") + "," +
               number(bandwidthPercent(bps, link_bits_per_second), "%.6f") + "\n";
    }
    return csv;
}

}  // namespace facsimile::stream
