#include "ui/panel_network.hpp"

#include <cstdio>
#include <cstring>
#include <fstream>

#include "stream/statistics.hpp"
#include "ui/stream_session.hpp"
#include "ui/suite_state.hpp"

namespace facsimile::ui {
namespace {

ImVec4 stateColour(stream::ConnectionState state) {
    switch (state) {
        case stream::ConnectionState::Streaming:
            return ImVec4(0.5f, 0.9f, 0.5f, 1.0f);
        case stream::ConnectionState::Connecting:
            return ImVec4(0.9f, 0.85f, 0.4f, 1.0f);
        case stream::ConnectionState::Failed:
            return ImVec4(1.0f, 0.45f, 0.4f, 1.0f);
        default:
            return ImGui::GetStyleColorVec4(ImGuiCol_Text);
    }
}

bool intField(const char* label, int& value, int min, int max, const char* help,
              float width_in_fonts = 6.0f) {
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * width_in_fonts);
    bool changed = ImGui::InputInt(label, &value, 1, 10);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s (%d..%d)", help, min, max);
    return changed;
}

}  // namespace

void NetworkPanel::drawSettings(SuiteState& state) {
    auto& s = session_.settings;
    if (!fields_loaded_) {  // the session may have been set up from the command line
        std::snprintf(demo_source_, sizeof demo_source_, "%s", session_.demo_source.c_str());
        std::snprintf(host_, sizeof host_, "%s", s.host.c_str());
        std::snprintf(subject_, sizeof subject_, "%s", s.subject.c_str());
        fields_loaded_ = true;
    }
    bool running = session_.active();
    if (running) ImGui::BeginDisabled();
    ImGui::Checkbox("Local demo server", &session_.use_demo_server);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("Serve a stream on loopback from inside the suite");
    if (session_.use_demo_server) {
        ImGui::SameLine();
        ImGui::Checkbox("loop", &session_.demo_loop);
        ImGui::SameLine();
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 16);
        if (ImGui::InputTextWithHint("Source", "the six basic expressions", demo_source_,
                                     sizeof demo_source_))
            session_.demo_source = demo_source_;
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip(
                "A script (one expression a line), an OpenFace 2.x CSV, a tracker's recording "
                "(MediaPipe .jsonl, Live Link), or a live tracker: livelink://0.0.0.0:11111, "
                "facsvatar://127.0.0.1:5571");
    } else {
        // The key-frame source by URL scheme, from the registry: tcp is the paper's protocol.
        ImGui::SameLine();
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 5);
        if (ImGui::BeginCombo("Source", s.scheme.c_str())) {
            for (const stream::KeyFrameSourceKind& kind : stream::keyFrameSourceKinds()) {
                if (ImGui::Selectable(std::string(kind.scheme).c_str(), s.scheme == kind.scheme))
                    s.scheme = std::string(kind.scheme);
                if (ImGui::IsItemHovered())
                    ImGui::SetTooltip("%s", std::string(kind.description).c_str());
            }
            ImGui::EndCombo();
        }
        ImGui::SameLine();
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 9);
        if (ImGui::InputText("IP Address", host_, sizeof host_)) s.host = host_;
        ImGui::SameLine();
        intField("Port", s.port, 1, 65535, "the server's TCP port", 8.0f);
        // NATS (and any source that takes one): the stream's subject on that server's cluster.
        if (const stream::KeyFrameSourceKind* kind = stream::findKeyFrameSource(s.scheme);
            kind && kind->takes_subject) {
            ImGui::SetNextItemWidth(ImGui::GetFontSize() * 16);
            if (ImGui::InputTextWithHint("Subject", "face.alice", subject_, sizeof subject_))
                s.subject = subject_;
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip(
                    "The stream's NATS subject (serve --publish): tokens separated "
                    "by '.', no wildcards");
        }
    }
    intField("Buffer Size", s.buffer_size, 1, stream::PlayerSettings::kMaxBufferSize,
             "Receiver buffer, packets");
    ImGui::SameLine();
    intField("Player Buffer Size", s.player_buffer_size, 1, s.buffer_size,
             "Playout FIFO, packets; at most Buffer Size");
    intField("Player Speed", s.speed_ms, 1, 1000, "ms per key-frame transition");
    ImGui::SameLine();
    intField("Server Buffer Threshold", s.threshold_percent, 1, 100,
             "percent of Buffer Size at which to resume");
    ImGui::Checkbox("Use co-occurrence rules", &s.use_rules);
    ImGui::SameLine();
    int mixer = s.mixer == facs::MixerKind::Average ? 0 : 1;
    if (ImGui::RadioButton("Average", mixer == 0)) s.mixer = facs::MixerKind::Average;
    ImGui::SameLine();
    if (ImGui::RadioButton("Maximum", mixer == 1)) s.mixer = facs::MixerKind::Maximum;
    drawStreamMode();
    if (running) ImGui::EndDisabled();
    ImGui::Checkbox("Idle sway and blinks", &session_.idle_motion);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "Liveliness for streams without head pose or blinks: a slow head sway while the "
            "stream moves no head channel, and about 17 blinks a minute. Off while calibrating.");

    // Each problem under the field's label on this panel.
    std::vector<std::string> problems;
    for (const auto& problem : stream::validate(s))
        problems.push_back(problem.describe(figure4Label));
    for (const auto& problem : stream::validate(session_.encoding))
        problems.push_back(problem.describe(serverFieldLabel));
    for (const auto& problem : problems)
        ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.4f, 1.0f), "%s", problem.c_str());
    if (running || !problems.empty()) ImGui::BeginDisabled();
    if (ImGui::Button("START")) session_.start(state);
    if (running || !problems.empty()) ImGui::EndDisabled();
    ImGui::SameLine();
    if (!running) ImGui::BeginDisabled();
    if (ImGui::Button("STOP")) session_.stop();
    ImGui::SameLine();
    if (ImGui::Button(session_.paused() ? "Play" : "Pause")) session_.togglePause();
    if (!running) ImGui::EndDisabled();
    ImGui::SameLine();
    const bool can_reconnect = session_.canReconnect();
    if (!can_reconnect) ImGui::BeginDisabled();
    if (ImGui::Button("RECONNECT")) session_.reconnect(state);
    if (!can_reconnect) ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
        ImGui::SetTooltip(
            "After a failed session: connect again, starting from the face shown\n(what the failed "
            "session has not played yet is dropped)");
    ImGui::SameLine();
    const auto& snap = session_.snapshot();
    ImGui::TextColored(stateColour(snap.connection), "%s", session_.summary().c_str());
    if (!snap.last_error.empty()) {
        ImGui::SameLine();
        ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.4f, 1.0f), "%s", snap.last_error.c_str());
    }
    if (running || snap.session > 1) {
        std::string details =
            "session " + std::to_string(snap.session) + "  mode " +
            (snap.stream_mode.empty() ? std::string("full (the paper's)") : snap.stream_mode);
        char heard[96];
        if (snap.connection == stream::ConnectionState::Streaming) {
            std::snprintf(heard, sizeof heard, "  last heard %.1f s ago  in %.0f bit/s (last 5 s)",
                          snap.seconds_since_heard, session_.receivedBitsPerSecond());
            details += heard;
        }
        ImGui::TextDisabled("%s", details.c_str());
    }
    const auto& c = snap.counters;
    ImGui::TextDisabled(
        "received %zu  played %zu  rejected %zu  pauses %zu  resumes %zu  errors %zu  bytes in "
        "%llu out %llu",
        c.packets_received, c.packets_played, c.packets_rejected, c.pauses, c.resumes, c.errors,
        static_cast<unsigned long long>(c.bytes_received),
        static_cast<unsigned long long>(c.bytes_sent));
}

void NetworkPanel::drawStreamMode() {
    auto& s = session_.settings;
    auto& encoding = session_.encoding;
    static constexpr const char* kModes[] = {"full (the paper's packets)", "changes", "keyframes",
                                             "live"};
    int mode = static_cast<int>(encoding.mode);
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 11);
    if (ImGui::Combo("Stream mode", &mode, kModes, IM_ARRAYSIZE(kModes)))
        encoding.mode = static_cast<stream::StreamMode>(mode);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "Offered to the server in a hello; a paper-only server still sends the paper's "
            "packets.\nchanges: only AUs whose value changed; keyframes: a timed key frame only "
            "when interpolation would miss by more than the tolerance; live: each frame at once "
            "when the "
            "player's prediction would miss by more than the tolerance, for calls "
            "(docs/protocol.md)");
    if ((encoding.mode == stream::StreamMode::Keyframes ||
         encoding.mode == stream::StreamMode::Live) &&
        session_.use_demo_server) {
        ImGui::SameLine();
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 5);
        ImGui::InputDouble("Tolerance", &encoding.tolerance, 0.0, 0.0, "%.3f");
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("The demo server's largest miss, in AU intensity (0..1]");
    }
    ImGui::SameLine();
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 5);
    ImGui::InputDouble("Silence Timeout", &s.silence_timeout_seconds, 0.0, 0.0, "%.1f");
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "Seconds without a byte from the server, while waiting for the stream, after which "
            "the connection is taken for dead (0 never)");
}

void NetworkPanel::drawLog() {
    filter_.Draw("filter##log", ImGui::GetFontSize() * 12);
    ImGui::SameLine();
    ImGui::Checkbox("auto-scroll", &auto_scroll_);
    const auto& snap = session_.snapshot();
    if (snap.log_dropped > 0) {
        ImGui::SameLine();
        ImGui::TextDisabled("(%llu older lines not kept)",
                            static_cast<unsigned long long>(snap.log_dropped));
    }
    ImGui::BeginChild("##log", ImVec2(0, 0), true, ImGuiWindowFlags_HorizontalScrollbar);
    auto lineOf = [](const stream::LogEntry& entry) {
        const char* arrow = entry.direction == stream::LogDirection::Received ? "<-"
                            : entry.direction == stream::LogDirection::Sent   ? "->"
                                                                              : "  ";
        char prefix[64];
        std::snprintf(prefix, sizeof prefix, "%8.3f %s ", entry.seconds, arrow);
        return prefix + entry.text;
    };
    // Which lines pass the filter; without one, every line (and none is formatted to find out).
    const bool filtering = filter_.IsActive();
    shown_.clear();
    if (filtering)
        for (std::size_t i = 0; i < snap.log.size(); ++i)
            if (filter_.PassFilter(lineOf(snap.log[i]).c_str())) shown_.push_back(i);
    const int count = static_cast<int>(filtering ? shown_.size() : snap.log.size());
    // Only the lines in view are formatted and drawn.
    ImGuiListClipper clipper;
    clipper.Begin(count);
    while (clipper.Step()) {
        for (int row = clipper.DisplayStart; row < clipper.DisplayEnd; ++row) {
            const auto& entry = snap.log[filtering ? shown_[static_cast<std::size_t>(row)]
                                                   : static_cast<std::size_t>(row)];
            ImVec4 colour = ImGui::GetStyleColorVec4(ImGuiCol_Text);
            if (entry.kind == stream::LogKind::Error) colour = ImVec4(1.0f, 0.45f, 0.4f, 1.0f);
            if (entry.kind == stream::LogKind::Control) colour = ImVec4(0.55f, 0.75f, 1.0f, 1.0f);
            if (entry.kind == stream::LogKind::Info)
                colour = ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled);
            ImGui::TextColored(colour, "%s", lineOf(entry).c_str());
        }
    }
    if (auto_scroll_ && ImGui::GetScrollY() >= ImGui::GetScrollMaxY() - 1.0f)
        ImGui::SetScrollHereY(1.0f);
    ImGui::EndChild();
}

void NetworkPanel::drawStatistics(SuiteState& state) {
    const auto& snap = session_.snapshot();
    double link = session_.settings.link_bits_per_second;
    ImGui::TextDisabled("Table 5: per expression, on a %.0f Mbit/s link", link / 1e6);
    ImGui::SameLine();
    if (ImGui::SmallButton("Export CSV...")) ImGui::OpenPopup("export-csv");
    if (ImGui::BeginPopup("export-csv")) {
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 20);
        ImGui::InputText("##csv", csv_path_, sizeof csv_path_);
        if (ImGui::Button("Save")) {
            std::ofstream out(csv_path_);
            out << stream::statisticsCsv(snap.expressions, link);
            out.close();
            if (out) {
                state.setStatus(std::string("Wrote the statistics to ") + csv_path_);
            } else {
                state.setStatus(std::string(csv_path_) + ": cannot write the file", true);
            }
            ImGui::CloseCurrentPopup();
        }
        ImGui::EndPopup();
    }
    ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV |
                            ImGuiTableFlags_ScrollY | ImGuiTableFlags_SizingFixedFit;
    if (!ImGui::BeginTable("##table5", 8, flags)) return;
    ImGui::TableSetupScrollFreeze(0, 1);
    for (const char* heading : {"expression", "packet", "received", "played", "bytes", "receive s",
                                "playback s", "bandwidth"}) {
        ImGui::TableSetupColumn(heading);
    }
    ImGui::TableHeadersRow();
    for (const auto& row : snap.expressions) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(row.name.empty() ? "-" : row.name.c_str());
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(row.expression.c_str());
        ImGui::TableNextColumn();
        ImGui::Text("%zu", row.received);
        ImGui::TableNextColumn();
        ImGui::Text("%zu", row.played);
        ImGui::TableNextColumn();
        ImGui::Text("%.0f", row.bytesPerPacket());
        ImGui::TableNextColumn();
        ImGui::Text("%.4f", row.meanReceiveSeconds());
        ImGui::TableNextColumn();
        ImGui::Text("%.4f", row.meanPlaybackSeconds());
        ImGui::TableNextColumn();
        double bps = row.bandwidthBitsPerSecond();
        ImGui::Text("%.0f bit/s (%.5f%%)", bps, stream::bandwidthPercent(bps, link));
    }
    ImGui::EndTable();
}

void NetworkPanel::draw(SuiteState& state) {
    drawSettings(state);
    ImGui::Separator();
    if (ImGui::BeginTabBar("##network-views")) {
        if (ImGui::BeginTabItem("Log")) {
            drawLog();
            ImGui::EndTabItem();
        }
        if (ImGui::BeginTabItem("Statistics")) {
            drawStatistics(state);
            ImGui::EndTabItem();
        }
        ImGui::EndTabBar();
    }
}

}  // namespace facsimile::ui
