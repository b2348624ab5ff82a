#include "ui/panel_muscles.hpp"

#include <imgui.h>

#include <algorithm>
#include <cstring>

#include "ui/suite_state.hpp"

namespace facsimile::ui {
namespace {

// A row of the panel: one channel, or a Left_/Right_ pair shown as one muscle.
struct Row {
    std::string label;
    int left = -1;  // or the single channel
    int right = -1;
};

std::vector<Row> rowsOfKind(const SuiteState& state, face::ChannelKind kind) {
    std::vector<Row> rows;
    const auto& rig = state.model.rig;
    for (std::size_t i = 0; i < rig.channelCount(); ++i) {
        const auto& c = rig.channel(i);
        if (c.kind != kind) continue;
        if (c.name.rfind("Right_", 0) == 0 && state.mirrorOf(i) >= 0)
            continue;  // shown with its Left_
        Row row;
        row.left = static_cast<int>(i);
        if (c.name.rfind("Left_", 0) == 0) {
            row.right = state.mirrorOf(i);
            if (row.right >= 0) row.label = c.name.substr(5);
        }
        if (row.label.empty()) row.label = c.name;
        std::replace(row.label.begin(), row.label.end(), '_', ' ');
        rows.push_back(row);
    }
    return rows;
}

bool matchesFilter(const Row& row, const char* filter) {
    if (!*filter) return true;
    std::string haystack = row.label, needle = filter;
    auto lower = [](std::string& s) { std::transform(s.begin(), s.end(), s.begin(), ::tolower); };
    lower(haystack);
    lower(needle);
    return haystack.find(needle) != std::string::npos;
}

void channelSlider(SuiteState& state, int channel, const char* side, float width) {
    const auto& c = state.model.rig.channel(static_cast<std::size_t>(channel));
    float value = state.activations[static_cast<std::size_t>(channel)];
    ImGui::PushID(channel);
    ImGui::SetNextItemWidth(width);
    std::string format = std::string(side) + " %.2f";
    bool changed = ImGui::SliderFloat("##value", &value, c.min_value, c.max_value, format.c_str());
    // One undo step per drag: remember the state when the drag starts, before it changes.
    if (ImGui::IsItemActivated()) state.checkpoint("move " + c.name);
    if (changed) state.setActivation(static_cast<std::size_t>(channel), value);
    if (ImGui::IsItemClicked(ImGuiMouseButton_Right)) {
        state.checkpoint("zero " + c.name);
        state.setActivation(static_cast<std::size_t>(channel), 0.0f);
    }
    if (ImGui::IsItemHovered()) {
        ImGui::SetTooltip("%s\n%s\nrange %.1f..%.1f; right-click resets", c.name.c_str(),
                          c.description.c_str(), static_cast<double>(c.min_value),
                          static_cast<double>(c.max_value));
    }
    ImGui::PopID();
}

void drawRows(SuiteState& state, const std::vector<Row>& rows, const char* filter) {
    float full = ImGui::GetContentRegionAvail().x;
    float name_width = std::min(full * 0.42f, ImGui::GetFontSize() * 12.5f);
    float spacing = ImGui::GetStyle().ItemSpacing.x;
    for (const auto& row : rows) {
        if (!matchesFilter(row, filter)) continue;
        bool selected = state.render_options.selected_channel == row.left ||
                        (row.right >= 0 && state.render_options.selected_channel == row.right);
        bool active =
            state.activations[static_cast<std::size_t>(row.left)] != 0.0f ||
            (row.right >= 0 && state.activations[static_cast<std::size_t>(row.right)] != 0.0f);
        ImGui::PushID(row.left);
        if (active) ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.85f, 0.45f, 1.0f));
        if (ImGui::Selectable(row.label.c_str(), selected, 0, ImVec2(name_width, 0))) {
            state.render_options.selected_channel = selected ? -1 : row.left;
        }
        if (active) ImGui::PopStyleColor();
        ImGui::PopID();
        ImGui::SameLine(name_width + spacing);
        float remaining = ImGui::GetContentRegionAvail().x;
        if (row.right >= 0) {
            float half = (remaining - spacing) / 2.0f;
            channelSlider(state, row.left, "L", half);
            ImGui::SameLine();
            channelSlider(state, row.right, "R", half);
        } else {
            channelSlider(state, row.left, "", remaining);
        }
    }
}

}  // namespace

void MusclesPanel::draw(SuiteState& state) {
    if (ImGui::Button("Reset all")) {
        state.checkpoint("reset all muscles");
        state.resetActivations();
    }
    ImGui::SameLine();
    ImGui::Checkbox("Symmetry lock", &state.symmetry_lock);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("Moving a left or right muscle moves its mirror too");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint("##filter", "filter", filter_, sizeof filter_);

    int active = static_cast<int>(std::count_if(state.activations.begin(), state.activations.end(),
                                                [](float v) { return v != 0.0f; }));
    ImGui::TextDisabled("%d of %zu channels active", active, state.activations.size());
    ImGui::Separator();
    ImGui::BeginChild("##channels");
    struct Group {
        const char* title;
        face::ChannelKind kind;
    };
    const Group groups[] = {{"Linear muscles", face::ChannelKind::Linear},
                            {"Sphincters", face::ChannelKind::Sphincter},
                            {"Sheets", face::ChannelKind::Sheet},
                            {"Jaw", face::ChannelKind::Jaw},
                            {"Head", face::ChannelKind::Head},
                            {"Eyes", face::ChannelKind::Eyes}};
    for (const auto& group : groups) {
        auto rows = rowsOfKind(state, group.kind);
        if (rows.empty()) continue;
        if (ImGui::CollapsingHeader(group.title, ImGuiTreeNodeFlags_DefaultOpen))
            drawRows(state, rows, filter_);
    }
    ImGui::EndChild();
}

}  // namespace facsimile::ui
