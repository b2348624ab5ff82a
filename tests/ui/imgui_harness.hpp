#pragma once
// A headless Dear ImGui context (no window, no GL) for panel tests, with synthetic mouse
// input the 1.86 way (io.MousePos / io.MouseDown).

#include <functional>
#include <optional>

#include <imgui.h>
#include <imgui_internal.h>

namespace facsimile::test {

class ImGuiHarness {
public:
    explicit ImGuiHarness(ImVec2 display = ImVec2(1280, 800)) {
        context_ = ImGui::CreateContext();
        ImGuiIO& io = ImGui::GetIO();
        io.IniFilename = nullptr;
        io.DisplaySize = display;
        io.DeltaTime = 1.0f / 60.0f;
        unsigned char* pixels = nullptr;
        int width = 0, height = 0;
        io.Fonts->GetTexDataAsRGBA32(&pixels, &width, &height);
    }
    ~ImGuiHarness() { ImGui::DestroyContext(context_); }
    ImGuiHarness(const ImGuiHarness&) = delete;
    ImGuiHarness& operator=(const ImGuiHarness&) = delete;

    /// Runs one frame drawing `body` inside a full-screen window.
    void frame(const std::function<void()>& body) {
        ImGui::NewFrame();
        ImGui::SetNextWindowPos(ImVec2(0, 0));
        ImGui::SetNextWindowSize(ImGui::GetIO().DisplaySize);
        ImGui::Begin("harness", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoSavedSettings);
        body();
        ImGui::End();
        ImGui::Render();
    }

    /// Moves the mouse to `at`, presses and releases the left button over a few frames.
    void click(ImVec2 at, const std::function<void()>& body) {
        ImGuiIO& io = ImGui::GetIO();
        io.MousePos = at;
        frame(body);
        io.MouseDown[0] = true;
        frame(body);
        io.MouseDown[0] = false;
        frame(body);
    }

    /// Finds where the item `label` is drawn by sweeping the mouse until ImGui reports it hovered.
    /// `label` is resolved in the harness window's ID scope, so it must be drawn by `body` outside
    /// any child window or PushID.
    std::optional<ImVec2> locate(const char* label, const std::function<void()>& body, float step = 4.0f) {
        ImGuiIO& io = ImGui::GetIO();
        for (float y = step / 2; y < io.DisplaySize.y; y += step) {
            for (float x = step / 2; x < io.DisplaySize.x; x += step * 4) {
                io.MousePos = ImVec2(x, y);
                bool hovered = false;
                frame([&] {
                    body();
                    hovered = ImGui::GetCurrentContext()->HoveredId == ImGui::GetID(label);
                });
                if (hovered) return ImVec2(x, y);
            }
        }
        return std::nullopt;
    }

private:
    ImGuiContext* context_;
};

}  // namespace facsimile::test
