#include "ui/panel_buffers.hpp"

#include <algorithm>

#include <imgui.h>

#include "ui/stream_session.hpp"

namespace facsimile::ui {
namespace {

constexpr ImU32 kReceiverColour = IM_COL32(90, 170, 240, 255);
constexpr ImU32 kPlayoutColour = IM_COL32(240, 180, 70, 255);
constexpr ImU32 kThresholdColour = IM_COL32(240, 90, 90, 255);
constexpr ImU32 kPauseColour = IM_COL32(240, 90, 90, 160);
constexpr ImU32 kResumeColour = IM_COL32(110, 220, 110, 160);

// A horizontal fill bar with an optional threshold tick.
void fillBar(const char* label, std::size_t fill, std::size_t capacity, ImU32 colour, std::size_t threshold) {
    ImGui::Text("%-9s %4zu / %-4zu", label, fill, capacity);
    ImGui::SameLine();
    ImVec2 origin = ImGui::GetCursorScreenPos();
    float width = ImGui::GetContentRegionAvail().x;
    float height = ImGui::GetFrameHeight();
    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + height), ImGui::GetColorU32(ImGuiCol_FrameBg));
    float fraction = capacity ? static_cast<float>(fill) / static_cast<float>(capacity) : 0.0f;
    draw->AddRectFilled(origin, ImVec2(origin.x + width * std::min(fraction, 1.0f), origin.y + height), colour);
    if (threshold > 0 && capacity > 0) {
        float x = origin.x + width * static_cast<float>(threshold) / static_cast<float>(capacity);
        draw->AddLine(ImVec2(x, origin.y - 2), ImVec2(x, origin.y + height + 2), kThresholdColour, 2.0f);
    }
    ImGui::Dummy(ImVec2(width, height));
}

}  // namespace

void BuffersPanel::draw(SuiteState&) {
    const auto& snap = session_.snapshot();
    fillBar("Receiver", snap.receiver_fill, snap.receiver_capacity, kReceiverColour, snap.resume_fill);
    fillBar("Playout", snap.playout_fill, snap.playout_capacity, kPlayoutColour, 0);
    ImGui::Text("player_buffer_state %d   current_frame_state %d   flow %s", snap.player_buffer_state,
                snap.current_frame_state, snap.paused_by_flow_control ? "PAUSED ({-1} sent)" : "open");
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 12);
    ImGui::ProgressBar(static_cast<float>(snap.interpolation_progress), ImVec2(ImGui::GetFontSize() * 12, 0), "");
    ImGui::SameLine();
    ImGui::Text("interpolating towards %s %s", snap.current_key_frame.empty() ? "-" : snap.current_key_frame.c_str(),
                snap.current_refined.empty() ? "" : ("(" + snap.current_refined + ")").c_str());

    // Timeline: both fills over the last minute, pauses (red) and resumes (green) as marks.
    ImVec2 origin = ImGui::GetCursorScreenPos();
    ImVec2 size = ImGui::GetContentRegionAvail();
    size.y = std::max(size.y - ImGui::GetTextLineHeightWithSpacing(), ImGui::GetFontSize() * 4);
    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y), ImGui::GetColorU32(ImGuiCol_FrameBg));
    double now = snap.seconds;
    double span = 60.0;
    auto xOf = [&](double t) { return origin.x + size.x * static_cast<float>(1.0 - (now - t) / span); };
    float capacity = static_cast<float>(std::max<std::size_t>(snap.receiver_capacity, 1));
    auto yOf = [&](std::size_t fill) { return origin.y + size.y * (1.0f - static_cast<float>(fill) / capacity); };
    if (snap.resume_fill > 0) {
        float y = yOf(snap.resume_fill);
        draw->AddLine(ImVec2(origin.x, y), ImVec2(origin.x + size.x, y), kThresholdColour, 1.0f);
    }
    for (const auto& e : snap.flow_events) {
        if (now - e.seconds > span) continue;
        float x = xOf(e.seconds);
        draw->AddLine(ImVec2(x, origin.y), ImVec2(x, origin.y + size.y), e.pause ? kPauseColour : kResumeColour, 1.5f);
    }
    for (int series = 0; series < 2; ++series) {
        ImVec2 previous{};
        bool have = false;
        for (const auto& s : snap.fill_history) {
            if (now - s.seconds > span) continue;
            ImVec2 point(xOf(s.seconds), yOf(series == 0 ? s.receiver_fill : s.playout_fill));
            // Fill levels hold until the next sample, so draw steps.
            if (have) {
                draw->AddLine(previous, ImVec2(point.x, previous.y), series == 0 ? kReceiverColour : kPlayoutColour, 2.0f);
                draw->AddLine(ImVec2(point.x, previous.y), point, series == 0 ? kReceiverColour : kPlayoutColour, 2.0f);
            }
            previous = point;
            have = true;
        }
        if (have) draw->AddLine(previous, ImVec2(xOf(now), previous.y), series == 0 ? kReceiverColour : kPlayoutColour, 2.0f);
    }
    ImGui::Dummy(size);
    ImGui::TextColored(ImColor(kReceiverColour), "Receiver");
    ImGui::SameLine();
    ImGui::TextColored(ImColor(kPlayoutColour), "Playout");
    ImGui::SameLine();
    ImGui::TextColored(ImColor(kThresholdColour), "threshold");
    ImGui::SameLine();
    ImGui::TextColored(ImColor(kPauseColour), "pause");
    ImGui::SameLine();
    ImGui::TextColored(ImColor(kResumeColour), "resume");
    ImGui::SameLine();
    ImGui::TextDisabled("  last 60 s");
}

}  // namespace facsimile::ui
