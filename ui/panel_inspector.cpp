#include "ui/panel_inspector.hpp"

#include <imgui.h>

#include "ui/suite_state.hpp"

namespace facsimile::ui {

void InspectorPanel::draw(SuiteState& state) {
    int mixer = state.mixer == facs::MixerKind::Average ? 0 : 1;
    bool changed = ImGui::RadioButton("Average", &mixer, 0);
    ImGui::SameLine();
    changed |= ImGui::RadioButton("Maximum", &mixer, 1);
    ImGui::SameLine();
    changed |= ImGui::Checkbox("Co-occurrence rules", &state.use_rules);
    if (changed) {
        state.mixer = mixer == 0 ? facs::MixerKind::Average : facs::MixerKind::Maximum;
        state.reevaluate(true);
    }
    if (!state.evaluation) {
        ImGui::TextDisabled("Compose an expression to see how it is blended and mixed.");
        return;
    }
    const facs::Evaluation& result = *state.evaluation;
    ImGui::Text("input   %s", facs::formatFacs(result.blend.input).c_str());
    ImGui::Text("output  %s", facs::formatFacs(result.blend.output).c_str());
    if (!result.uncalibrated.empty()) {
        std::string list;
        for (const auto& au : result.uncalibrated) list += " " + au;
        ImGui::TextColored(ImVec4(1.0f, 0.75f, 0.3f, 1.0f), "not calibrated (no effect):%s", list.c_str());
    }
    if (ImGui::CollapsingHeader("Rules fired", ImGuiTreeNodeFlags_DefaultOpen)) {
        if (!state.use_rules) {
            ImGui::TextDisabled("rules are off");
        } else if (result.blend.trace.empty()) {
            ImGui::TextDisabled("none fired");
        }
        for (const auto& firing : result.blend.trace) {
            ImGui::BulletText("%s", firing.summary.c_str());
            if (ImGui::IsItemHovered()) {
                ImGui::SetTooltip("%s (%s)\nsource: %s%s", firing.rule_id.c_str(),
                                  std::string(facs::ruleKindName(firing.kind)).c_str(), firing.source.c_str(),
                                  firing.confirmed ? "" : "\nunconfirmed by the research");
            }
        }
    }
    const auto& table = result.contributions;
    ImGui::Checkbox("all channels", &show_all_channels);
    int columns = static_cast<int>(table.labels.size()) + 2;
    if (columns > 64) columns = 64;
    ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_ScrollY |
                            ImGuiTableFlags_ScrollX | ImGuiTableFlags_SizingFixedFit;
    if (!ImGui::BeginTable("##contributions", columns, flags)) return;
    ImGui::TableSetupScrollFreeze(1, 1);
    ImGui::TableSetupColumn("muscle");
    for (int c = 0; c < columns - 2; ++c) ImGui::TableSetupColumn(table.labels[static_cast<std::size_t>(c)].c_str());
    ImGui::TableSetupColumn(state.mixer == facs::MixerKind::Average ? "average" : "maximum");
    ImGui::TableHeadersRow();
    for (std::size_t r = 0; r < table.channels.size(); ++r) {
        if (table.active[r] == 0 && !show_all_channels) continue;
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(table.channels[r].c_str());
        for (int c = 0; c < columns - 2; ++c) {
            ImGui::TableNextColumn();
            float v = table.values[r][static_cast<std::size_t>(c)];
            if (v == 0.0f) {
                ImGui::TextDisabled("0.0");
            } else {
                ImGui::Text("%.2f", static_cast<double>(v));
            }
        }
        ImGui::TableNextColumn();
        ImGui::TextColored(ImVec4(1.0f, 0.85f, 0.45f, 1.0f), "%.2f", static_cast<double>(table.mixed[r]));
    }
    ImGui::EndTable();
}

}  // namespace facsimile::ui
