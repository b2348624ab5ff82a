#include "ui/panel_composer.hpp"

#include <cstring>

#include <imgui.h>

#include "ui/suite_state.hpp"

namespace facsimile::ui {

void ComposerPanel::syncTextFrom(const SuiteState& state) {
    std::string text = facs::formatFacs(state.composed);
    if (text == last_synced_) return;
    std::strncpy(text_, text.c_str(), sizeof text_ - 1);
    text_[sizeof text_ - 1] = '\0';
    last_synced_ = text;
    error_.clear();
}

void ComposerPanel::setText(SuiteState& state, const std::string& text, bool undoable) {
    std::strncpy(text_, text.c_str(), sizeof text_ - 1);
    text_[sizeof text_ - 1] = '\0';
    try {
        state.compose(state.data.expressions.resolve(text), live, undoable);
        last_synced_ = facs::formatFacs(state.composed);
        error_.clear();
    } catch (const facs::NotationError& e) {
        error_ = "character " + std::to_string(e.position() + 1) + ": " + e.reason();
    }
}

void ComposerPanel::draw(SuiteState& state) {
    syncTextFrom(state);
    // Presets: the named expressions, e.g. the six basic emotions of the paper's Table 4.
    for (const auto& named : state.data.expressions.entries()) {
        if (ImGui::Button(named.name.c_str())) setText(state, named.name);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", facs::formatFacs(named.expression).c_str());
        ImGui::SameLine();
        if (ImGui::GetContentRegionAvail().x < ImGui::GetFontSize() * 6) ImGui::NewLine();
    }
    ImGui::NewLine();

    ImGui::TextUnformatted("FACS");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    bool typed = ImGui::InputTextWithHint("##facs", "e.g. 1+2+5B+26, L12:0.7, {1,6,12,14}", text_, sizeof text_);
    if (ImGui::IsItemActivated()) state.checkpoint("edit the FACS text");
    if (typed) setText(state, text_, false);
    if (!error_.empty()) ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.4f, 1.0f), "%s", error_.c_str());
    std::string packet = facs::formatPacket(state.composed);
    ImGui::TextDisabled("packet %s  (%zu bytes)", packet.c_str(), packet.size());
    ImGui::Checkbox("Live on the face", &live);
    ImGui::SameLine();
    if (ImGui::Button("Clear")) {
        state.compose({}, live);
        last_synced_.clear();
    }
    ImGui::Separator();

    // Chips: one row per AU with intensity and side.
    bool changed = false;
    std::size_t remove = state.composed.units.size();
    for (std::size_t i = 0; i < state.composed.units.size(); ++i) {
        facs::AuActivation unit = state.composed.units[i];  // edited as a copy so undo sees the old one
        ImGui::PushID(static_cast<int>(i));
        std::string name = state.data.catalogue.nameOf(facs::AuKey(unit.au));
        ImGui::Text("AU %-2d", unit.au);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", name.c_str());
        ImGui::SameLine();
        const char* sides[] = {"both", "L", "R"};
        int side = static_cast<int>(unit.side);
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 4.5f);
        if (ImGui::Combo("##side", &side, sides, 3)) {
            state.checkpoint("side of AU " + std::to_string(unit.au));
            unit.side = static_cast<facs::Side>(side);
            changed = true;
        }
        ImGui::SameLine();
        ImGui::SetNextItemWidth(-ImGui::GetFontSize() * 2);
        char letter = facs::intensityLetter(unit.intensity);
        std::string format = letter ? std::string("%.2f (") + letter + ")" : std::string("%.2f");
        bool moved = ImGui::SliderFloat("##intensity", &unit.intensity, 0.0f, 1.0f, format.c_str());
        if (ImGui::IsItemActivated()) state.checkpoint("intensity of AU " + std::to_string(unit.au));
        changed |= moved;
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s: degree of activation", name.c_str());
        ImGui::SameLine();
        if (ImGui::SmallButton("x")) remove = i;
        ImGui::PopID();
        state.composed.units[i] = unit;
    }
    if (remove < state.composed.units.size()) {
        state.checkpoint("remove AU " + std::to_string(state.composed.units[remove].au));
        state.composed.units.erase(state.composed.units.begin() + static_cast<std::ptrdiff_t>(remove));
        changed = true;
    }
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 14);
    std::string preview = "AU " + std::to_string(add_au_) + " " + state.data.catalogue.nameOf(facs::AuKey(add_au_));
    if (ImGui::BeginCombo("##add", preview.c_str())) {
        for (const auto& entry : state.data.catalogue.entries()) {
            std::string label = std::to_string(entry.au) + " " + entry.name;
            bool calibrated = state.library.contains(facs::AuKey(entry.au));
            if (!calibrated) ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
            if (ImGui::Selectable(label.c_str(), entry.au == add_au_)) add_au_ = entry.au;
            if (!calibrated) ImGui::PopStyleColor();
        }
        ImGui::EndCombo();
    }
    ImGui::SameLine();
    if (ImGui::Button("Add AU")) {
        bool present = false;
        for (const auto& unit : state.composed.units) present |= unit.au == add_au_ && unit.side == facs::Side::Both;
        if (!present) {
            state.checkpoint("add AU " + std::to_string(add_au_));
            state.composed.units.push_back({add_au_, 1.0f, facs::Side::Both});
            changed = true;
        }
    }
    if (changed) state.reevaluate(live);
}

}  // namespace facsimile::ui
