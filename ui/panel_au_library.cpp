#include "ui/panel_au_library.hpp"

#include <cstring>

#include <imgui.h>

#include "ui/suite_state.hpp"

namespace facsimile::ui {
namespace {

void copyInto(char* buffer, std::size_t size, const std::string& text) {
    std::strncpy(buffer, text.c_str(), size - 1);
    buffer[size - 1] = '\0';
}

}  // namespace

void AuLibraryPanel::drawFileRow(SuiteState& state) {
    std::string file = state.library_path.empty() ? "(unsaved library)" : state.library_path.filename().string();
    ImGui::TextUnformatted(file.c_str());
    if (ImGui::IsItemHovered() && !state.library_path.empty()) ImGui::SetTooltip("%s", state.library_path.c_str());
    if (state.library_dirty) {
        ImGui::SameLine();
        ImGui::TextColored(ImVec4(1.0f, 0.75f, 0.3f, 1.0f), "(unsaved changes)");
    }
    if (ImGui::Button("Open...")) {
        copyInto(path_buffer_, sizeof path_buffer_, state.library_path.string());
        ImGui::OpenPopup("Open library");
    }
    ImGui::SameLine();
    if (ImGui::Button("Save")) {
        if (state.library_path.empty()) {
            ImGui::OpenPopup("Save library as");
        } else {
            state.saveLibrary(state.library_path);
        }
    }
    ImGui::SameLine();
    if (ImGui::Button("Save as...")) {
        copyInto(path_buffer_, sizeof path_buffer_, state.library_path.string());
        ImGui::OpenPopup("Save library as");
    }
    for (const char* popup : {"Open library", "Save library as"}) {
        if (!ImGui::BeginPopup(popup)) continue;
        bool opening = std::strcmp(popup, "Open library") == 0;
        ImGui::TextUnformatted(opening ? "Open an AU library (JSON)" : "Save the AU library as (JSON)");
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 24);
        bool enter = ImGui::InputText("##path", path_buffer_, sizeof path_buffer_, ImGuiInputTextFlags_EnterReturnsTrue);
        if (ImGui::Button(opening ? "Open" : "Save") || enter) {
            if (opening) {
                state.openLibrary(path_buffer_);
            } else {
                state.saveLibrary(path_buffer_);
            }
            ImGui::CloseCurrentPopup();
        }
        ImGui::SameLine();
        if (ImGui::Button("Cancel")) ImGui::CloseCurrentPopup();
        ImGui::EndPopup();
    }
}

void AuLibraryPanel::drawRecordRow(SuiteState& state) {
    ImGui::TextUnformatted("AU");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 5);
    ImGui::InputTextWithHint("##record-key", "code", record_key, sizeof record_key);
    std::string reason;
    auto key = facs::AuKey::parse(record_key, &reason);
    if (record_key[0] == '\0') reason = "type an AU code (1-64) or a combination such as 1+4, or pick a row";
    ImGui::SameLine();
    bool exists = key && state.library.contains(*key);
    if (!key) ImGui::BeginDisabled();
    if (ImGui::Button(exists ? "Modify from sliders###record" : "Record from sliders###record")) {
        state.recordFromSliders(*key);
    }
    if (!key) ImGui::EndDisabled();
    if (key) {
        ImGui::SameLine();
        ImGui::TextDisabled("%s", state.data.catalogue.nameOf(*key).c_str());
    } else {
        ImVec4 colour = record_key[0] ? ImVec4(1.0f, 0.45f, 0.4f, 1.0f) : ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled);
        ImGui::TextColored(colour, "%s", reason.c_str());
    }
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 10);
    ImGui::SliderFloat("preview intensity", &preview_intensity, 0.0f, 1.0f, "%.2f");
    ImGui::SameLine();
    ImGui::Checkbox("uncalibrated", &show_uncalibrated);
}

void AuLibraryPanel::drawTable(SuiteState& state) {
    ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY | ImGuiTableFlags_BordersInnerV |
                            ImGuiTableFlags_SizingStretchProp;
    if (!ImGui::BeginTable("##units", 4, flags)) return;
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableSetupColumn("AU", ImGuiTableColumnFlags_WidthFixed, ImGui::GetFontSize() * 3.2f);
    ImGui::TableSetupColumn("FACS name", ImGuiTableColumnFlags_WidthStretch);
    ImGui::TableSetupColumn("muscles", ImGuiTableColumnFlags_WidthFixed, ImGui::GetFontSize() * 4);
    ImGui::TableSetupColumn("##actions", ImGuiTableColumnFlags_WidthFixed, ImGui::GetFontSize() * 5.5f);
    ImGui::TableHeadersRow();

    // Every FACS code, then the calibrated combinations after their first part.
    std::vector<facs::AuKey> keys;
    for (const auto& entry : state.data.catalogue.entries()) {
        facs::AuKey key(entry.au);
        if (show_uncalibrated || state.library.contains(key)) keys.push_back(key);
        for (const auto& combination : state.library.combinations()) {
            if (combination.parts().front() == entry.au) keys.push_back(combination);
        }
    }
    std::string selected = record_key;
    for (const auto& key : keys) {
        const facs::AuEntry* entry = state.library.find(key);
        std::string code = key.toString();
        ImGui::PushID(code.c_str());
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        if (!entry) ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
        if (ImGui::Selectable(code.c_str(), selected == code, ImGuiSelectableFlags_SpanAllColumns |
                                                                   ImGuiSelectableFlags_AllowItemOverlap)) {
            copyInto(record_key, sizeof record_key, code);
            if (entry) state.previewUnit(key, preview_intensity);
        }
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(state.data.catalogue.nameOf(key).c_str());
        ImGui::TableNextColumn();
        if (entry) {
            ImGui::Text("%zu", entry->muscles.size());
            if (ImGui::IsItemHovered()) {
                std::string list;
                for (const auto& [name, value] : entry->muscles) list += name + " " + std::to_string(value).substr(0, 4) + "\n";
                ImGui::SetTooltip("%s", list.c_str());
            }
        } else {
            ImGui::TextUnformatted("-");
        }
        if (!entry) ImGui::PopStyleColor();
        ImGui::TableNextColumn();
        if (entry) {
            if (ImGui::SmallButton("show")) state.previewUnit(key, preview_intensity);
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("Put this AU on the sliders at the preview intensity");
            ImGui::SameLine();
            if (ImGui::SmallButton("del")) {
                pending_delete_ = code;
                ImGui::OpenPopup("confirm-delete");
            }
        }
        if (ImGui::BeginPopup("confirm-delete")) {
            ImGui::Text("Delete AU %s from the library?", pending_delete_.c_str());
            if (ImGui::Button("Delete")) {
                if (auto parsed = facs::AuKey::parse(pending_delete_, nullptr)) state.deleteUnit(*parsed);
                ImGui::CloseCurrentPopup();
            }
            ImGui::SameLine();
            if (ImGui::Button("Keep")) ImGui::CloseCurrentPopup();
            ImGui::EndPopup();
        }
        ImGui::PopID();
    }
    ImGui::EndTable();
}

void AuLibraryPanel::draw(SuiteState& state) {
    drawFileRow(state);
    ImGui::Separator();
    drawRecordRow(state);
    ImGui::TextDisabled("%zu AUs calibrated", state.library.size());
    drawTable(state);
}

}  // namespace facsimile::ui
