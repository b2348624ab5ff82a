#include "ui/suite.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include <epoxy/gl.h>
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include "face/face_model.hpp"
#include "render/image_io.hpp"
#include "ui/panel_au_library.hpp"
#include "ui/panel_composer.hpp"
#include "ui/panel_inspector.hpp"
#include "ui/panel_muscles.hpp"
#include "ui/panel_viewport.hpp"
#include "ui/suite_state.hpp"

namespace facsimile::ui {
namespace {

constexpr ImGuiWindowFlags kPinnedWindow = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                           ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings |
                                           ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoBringToFrontOnFocus;

void glfwErrorToStderr(int code, const char* description) {
    std::fprintf(stderr, "facsimile: GLFW error %d: %s\n", code, description);
}

class Shell {
public:
    Shell(GLFWwindow* window, const face::FaceModel& model, const SuiteOptions& options)
        : window_(window), state_(model, facs::ShippedData::load()) {
        // One explicit list: the order here is the order of tabs in a zone and of the View menu.
        panels_.push_back(std::make_unique<MusclesPanel>());
        panels_.push_back(std::make_unique<AuLibraryPanel>());
        panels_.push_back(std::make_unique<ViewportPanel>());
        panels_.push_back(std::make_unique<ComposerPanel>());
        panels_.push_back(std::make_unique<InspectorPanel>());
        if (std::filesystem::exists(facs::defaultLibraryPath())) {
            state_.openLibrary(facs::defaultLibraryPath());
        } else {
            state_.library_path = facs::defaultLibraryPath();
            state_.setStatus("No AU library yet: record AUs from the sliders and save", false);
        }
        if (!options.expression.empty()) {
            try {
                state_.compose(state_.data.expressions.resolve(options.expression));
            } catch (const facs::NotationError& e) {
                state_.setStatus("--expression: " + std::string(e.what()), true);
            }
        }
    }

    /// Called when the user closes the window; returns true when it may close now.
    bool allowClose() {
        if (!state_.library_dirty || discard_confirmed_) return true;
        confirm_quit_ = true;
        return false;
    }

    void frame() {
        drawMenuBar();
        drawQuitGuard();
        const ImGuiViewport* main = ImGui::GetMainViewport();
        float status_height = ImGui::GetFrameHeight();
        Rect work{main->WorkPos.x, main->WorkPos.y, main->WorkSize.x, main->WorkSize.y - status_height};
        bool used[4] = {};
        for (const auto& p : panels_) {
            if (p->visible) used[static_cast<int>(p->zone)] = true;
        }
        ZoneLayout layout = computeLayout(work, layout_state_, used[0], used[1], used[2]);
        for (Zone zone : kAllZones) {
            if (used[static_cast<int>(zone)]) drawZone(zone, layout.zone(zone));
        }
        drawSplitter("##split-left", layout.splitter_left, layout_state_.left_width, +1, true);
        drawSplitter("##split-right", layout.splitter_right, layout_state_.right_width, -1, true);
        drawSplitter("##split-bottom", layout.splitter_bottom, layout_state_.bottom_height, -1, false);
        drawStatusBar(Rect{work.x, work.y + work.height, work.width, status_height});
    }

private:
    void drawMenuBar() {
        if (!ImGui::BeginMainMenuBar()) return;
        if (ImGui::BeginMenu("File")) {
            if (ImGui::MenuItem("Save AU library", "Ctrl+S")) saveLibrary();
            if (ImGui::MenuItem("Quit", "Ctrl+Q")) glfwSetWindowShouldClose(window_, GLFW_TRUE);
            ImGui::EndMenu();
        }
        if (ImGui::BeginMenu("View")) {
            for (auto& p : panels_) ImGui::MenuItem(p->title(), nullptr, &p->visible);
            ImGui::Separator();
            ImGui::MenuItem("Wireframe", nullptr, &state_.render_options.wireframe);
            ImGui::MenuItem("Muscle overlay", nullptr, &state_.render_options.muscle_overlay);
            ImGui::MenuItem("Influence heat map", nullptr, &state_.render_options.heat_map);
            if (ImGui::MenuItem("Reset camera", "F")) state_.camera = render::OrbitCamera{};
            ImGui::EndMenu();
        }
        ImGui::EndMainMenuBar();
        if (ImGui::IsKeyPressed(GLFW_KEY_F) && !ImGui::GetIO().WantTextInput) state_.camera = render::OrbitCamera{};
        if (ImGui::GetIO().KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_Q)) glfwSetWindowShouldClose(window_, GLFW_TRUE);
        if (ImGui::GetIO().KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_S)) saveLibrary();
    }

    void saveLibrary() {
        if (state_.library_path.empty()) state_.library_path = facs::defaultLibraryPath();
        state_.saveLibrary(state_.library_path);
    }

    void drawQuitGuard() {
        if (confirm_quit_) {
            ImGui::OpenPopup("Unsaved changes");
            confirm_quit_ = false;
        }
        if (!ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) return;
        ImGui::Text("The AU library %s has unsaved changes.", state_.library_path.filename().c_str());
        if (ImGui::Button("Save and quit")) {
            saveLibrary();
            if (!state_.library_dirty) glfwSetWindowShouldClose(window_, GLFW_TRUE);
            ImGui::CloseCurrentPopup();
        }
        ImGui::SameLine();
        if (ImGui::Button("Quit without saving")) {
            discard_confirmed_ = true;
            glfwSetWindowShouldClose(window_, GLFW_TRUE);
            ImGui::CloseCurrentPopup();
        }
        ImGui::SameLine();
        if (ImGui::Button("Cancel")) ImGui::CloseCurrentPopup();
        ImGui::EndPopup();
    }

    void drawZone(Zone zone, const Rect& rect) {
        ImGui::SetNextWindowPos(ImVec2(rect.x, rect.y));
        ImGui::SetNextWindowSize(ImVec2(rect.width, rect.height));
        std::string id = std::string("##zone-") + std::string(zoneName(zone));
        bool centre = zone == Zone::Centre;
        if (centre) ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(2, 2));
        ImGui::Begin(id.c_str(), nullptr, kPinnedWindow | (centre ? ImGuiWindowFlags_NoScrollbar : 0));
        if (centre) ImGui::PopStyleVar();
        if (ImGui::BeginTabBar("##tabs", ImGuiTabBarFlags_Reorderable)) {
            for (auto& p : panels_) {
                if (!p->visible || p->zone != zone) continue;
                if (ImGui::BeginTabItem(p->title())) {
                    p->draw(state_);
                    ImGui::EndTabItem();
                }
            }
            ImGui::EndTabBar();
        }
        ImGui::End();
    }

    // A draggable gap between zones; `sign` says whether dragging right/down grows the size.
    void drawSplitter(const char* id, const Rect& rect, float& size, float sign, bool vertical) {
        if (rect.empty()) return;
        ImGui::SetNextWindowPos(ImVec2(rect.x, rect.y));
        ImGui::SetNextWindowSize(ImVec2(rect.width, rect.height));
        ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
        ImGui::PushStyleVar(ImGuiStyleVar_WindowMinSize, ImVec2(1, 1));
        ImGui::Begin(id, nullptr, kPinnedWindow | ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoBackground);
        ImGui::InvisibleButton("##drag", ImVec2(rect.width, rect.height));
        if (ImGui::IsItemHovered() || ImGui::IsItemActive()) {
            ImGui::SetMouseCursor(vertical ? ImGuiMouseCursor_ResizeEW : ImGuiMouseCursor_ResizeNS);
            ImGui::GetWindowDrawList()->AddRectFilled(ImVec2(rect.x, rect.y),
                                                      ImVec2(rect.x + rect.width, rect.y + rect.height),
                                                      ImGui::GetColorU32(ImGuiCol_SeparatorHovered));
        }
        if (ImGui::IsItemActive()) {
            ImVec2 delta = ImGui::GetIO().MouseDelta;
            size += sign * (vertical ? delta.x : delta.y);
        }
        ImGui::End();
        ImGui::PopStyleVar(2);
    }

    void drawStatusBar(const Rect& rect) {
        ImGui::SetNextWindowPos(ImVec2(rect.x, rect.y));
        ImGui::SetNextWindowSize(ImVec2(rect.width, rect.height));
        ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(8, 2));
        ImGui::Begin("##status", nullptr, kPinnedWindow | ImGuiWindowFlags_NoScrollbar);
        ImGui::Text("%.0f fps", static_cast<double>(ImGui::GetIO().Framerate));
        ImGui::SameLine(0, 24);
        ImGui::Text("library %s%s", state_.library_path.filename().c_str(), state_.library_dirty ? " *" : "");
        ImGui::SameLine(0, 24);
        if (!state_.status.empty()) {
            ImVec4 colour = state_.status_is_error ? ImVec4(1.0f, 0.45f, 0.4f, 1.0f) : ImVec4(0.7f, 0.9f, 0.7f, 1.0f);
            ImGui::TextColored(colour, "%s", state_.status.c_str());
        }
        ImGui::End();
        ImGui::PopStyleVar();
    }

    GLFWwindow* window_;
    SuiteState state_;
    LayoutState layout_state_;
    std::vector<std::unique_ptr<Panel>> panels_;
    bool confirm_quit_ = false;
    bool discard_confirmed_ = false;
};

bool saveWindowScreenshot(const std::string& path, int width, int height) {
    render::Image image{width, height, std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height * 4)};
    std::vector<std::uint8_t> rows(image.rgba.size());
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
    std::size_t stride = static_cast<std::size_t>(width) * 4;
    for (int y = 0; y < height; ++y) {
        std::copy_n(rows.begin() + static_cast<std::ptrdiff_t>(y * stride), stride,
                    image.rgba.begin() + static_cast<std::ptrdiff_t>((height - 1 - y) * stride));
    }
    for (std::size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
    try {
        render::writePng(path, image);
        std::printf("wrote %s (%dx%d)\n", path.c_str(), width, height);
        return true;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "facsimile: %s\n", e.what());
        return false;
    }
}

}  // namespace

int runSuite(const SuiteOptions& options) {
    glfwSetErrorCallback(glfwErrorToStderr);
    if (!glfwInit()) {
        std::fprintf(stderr,
                     "facsimile: cannot open a window (no display?). Run it in a desktop session, or under a "
                     "virtual display:\n  xvfb-run -a -s '-screen 0 1600x1000x24' facsimile\n"
                     "Batch rendering needs no display: facsimile render --help\n");
        return 1;
    }
    face::FaceModel model = face::FaceModel::loadDefault();
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    GLFWwindow* window = glfwCreateWindow(options.width, options.height, "facsimile", nullptr, nullptr);
    if (!window) {
        std::fprintf(stderr, "facsimile: the window could not be created with OpenGL 3.3 core\n");
        glfwTerminate();
        return 1;
    }
    glfwMakeContextCurrent(window);
    glfwSwapInterval(options.quit_after_frames > 0 ? 0 : 1);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // settings live in the user's config folder, never the working directory
    ImGui::StyleColorsDark();
    ImGui::GetStyle().FrameRounding = 3.0f;
    ImGui::GetStyle().TabRounding = 3.0f;
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");

    int exit_code = 0;
    {
        Shell shell(window, model, options);
        int frames = 0;
        while (true) {
            if (glfwWindowShouldClose(window)) {
                if (shell.allowClose()) break;
                glfwSetWindowShouldClose(window, GLFW_FALSE);
            }
            glfwPollEvents();
            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();
            shell.frame();
            ImGui::Render();
            int width = 0, height = 0;
            glfwGetFramebufferSize(window, &width, &height);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glViewport(0, 0, width, height);
            glClearColor(0.08f, 0.08f, 0.09f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            ++frames;
            if (options.quit_after_frames > 0 && frames >= options.quit_after_frames) {
                if (!options.screenshot.empty() && !saveWindowScreenshot(options.screenshot, width, height)) {
                    exit_code = 1;
                }
                glfwSwapBuffers(window);
                break;
            }
            glfwSwapBuffers(window);
        }
    }
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window);
    glfwTerminate();
    return exit_code;
}

}  // namespace facsimile::ui
