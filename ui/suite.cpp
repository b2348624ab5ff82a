#include "ui/suite.hpp"

// epoxy must come before anything that includes GL headers (GLFW, the ImGui backends).
#include <epoxy/gl.h>
// (the blank line keeps clang-format from sorting GLFW above epoxy)

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "face/face_model.hpp"
#include "render/image_io.hpp"
#include "stream/protocol.hpp"
#include "ui/panel_au_library.hpp"
#include "ui/panel_buffers.hpp"
#include "ui/panel_composer.hpp"
#include "ui/panel_inspector.hpp"
#include "ui/panel_muscles.hpp"
#include "ui/panel_network.hpp"
#include "ui/panel_viewport.hpp"
#include "ui/settings.hpp"
#include "ui/shell.hpp"
#include "ui/stream_session.hpp"
#include "ui/suite_state.hpp"

namespace facsimile::ui {
namespace {

void glfwErrorToStderr(int code, const char* description) {
    std::fprintf(stderr, "facsimile: GLFW error %d: %s\n", code, description);
}

// Fonts are rebuilt at the new size (not stretched), and the style scaled from the defaults.
class UiScale {
  public:
    void apply(float scale) {
        scale_ = std::clamp(scale, 0.5f, 4.0f);
        ImGuiIO& io = ImGui::GetIO();
        io.Fonts->Clear();
        ImFontConfig config;
        config.SizePixels = std::round(13.0f * scale_);
        io.Fonts->AddFontDefault(&config);
        io.Fonts->Build();
        ImGui_ImplOpenGL3_DestroyFontsTexture();
        ImGui_ImplOpenGL3_CreateFontsTexture();
        ImGuiStyle style;
        ImGui::StyleColorsDark(&style);
        style.FrameRounding = 3.0f;
        style.TabRounding = 3.0f;
        style.ScaleAllSizes(scale_);
        ImGui::GetStyle() = style;
    }
    float scale() const { return scale_; }

  private:
    float scale_ = 1.0f;
};

std::vector<std::unique_ptr<Panel>> makePanels(StreamSession& stream) {
    // One explicit list: the order here is the order of tabs in a zone and of the View menu.
    std::vector<std::unique_ptr<Panel>> panels;
    panels.push_back(std::make_unique<MusclesPanel>());
    panels.push_back(std::make_unique<AuLibraryPanel>());
    panels.push_back(std::make_unique<ViewportPanel>());
    panels.push_back(std::make_unique<ComposerPanel>());
    panels.push_back(std::make_unique<InspectorPanel>());
    panels.push_back(std::make_unique<NetworkPanel>(stream));
    panels.push_back(std::make_unique<BuffersPanel>(stream));
    return panels;
}

bool saveWindowScreenshot(const std::string& path, int width, int height) {
    render::Image image{width, height,
                        std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height * 4)};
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
                     "facsimile: cannot open a window (no display?). Run it in a desktop session, "
                     "or under a "
                     "virtual display:\n  xvfb-run -a -s '-screen 0 1600x1000x24' facsimile\n"
                     "Batch rendering needs no display: facsimile render --help\n");
        return 1;
    }
    face::FaceModel model = face::FaceModel::loadDefault();
    std::filesystem::path settings_file = settingsPath();
    LoadedSettings loaded = loadSettings(settings_file);
    if (!loaded.problem.empty()) std::fprintf(stderr, "facsimile: %s\n", loaded.problem.c_str());
    bool scripted = options.quit_after_frames > 0;
    int width = loaded.settings.window_width, height = loaded.settings.window_height;

    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    GLFWwindow* window = glfwCreateWindow(width, height, "facsimile", nullptr, nullptr);
    if (!window) {
        std::fprintf(stderr, "facsimile: the window could not be created with OpenGL 3.3 core\n");
        glfwTerminate();
        return 1;
    }
    glfwMakeContextCurrent(window);
    glfwSwapInterval(scripted ? 0 : 1);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename =
        nullptr;  // settings live in the user's config folder, never the working directory
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    UiScale ui_scale;
    float content_scale = 1.0f, unused = 1.0f;
    glfwGetWindowContentScale(window, &content_scale, &unused);
    ui_scale.apply(loaded.settings.ui_scale > 0 ? loaded.settings.ui_scale : content_scale);

    int exit_code = 0;
    {
        SuiteState state(model, facs::ShippedData::load());
        StreamSession stream;
        state.toggle_playback = [&stream] { stream.togglePause(); };
        state.connection_summary = [&stream] { return stream.summary(); };
        Shell shell(state, makePanels(stream),
                    ShellHooks{[window] { glfwSetWindowShouldClose(window, GLFW_TRUE); },
                               [&ui_scale](float s) { ui_scale.apply(s); },
                               [&ui_scale] { return ui_scale.scale(); },
                               [&stream, &state] { stream.update(state); }});
        shell.applySettings(loaded.settings);
        if (!loaded.problem.empty()) state.setStatus(loaded.problem, true);
        if (std::filesystem::exists(facs::defaultLibraryPath())) {
            state.openLibrary(facs::defaultLibraryPath());
        } else {
            state.library_path = facs::defaultLibraryPath();
            state.setStatus("No AU library yet: record AUs from the sliders and save");
        }
        stream.applyPreferences(loaded.settings.network);
        if (!options.stream_source.empty()) {
            stream.demo_source = options.stream_source;
            // A file named relative to the folder the suite started in is kept by its full path:
            // the settings save it, and the next start may be from another folder.
            std::error_code error;
            const std::filesystem::path given(options.stream_source);
            if (given.is_relative() && std::filesystem::is_regular_file(given, error)) {
                const std::filesystem::path full = std::filesystem::absolute(given, error);
                if (!error) stream.demo_source = full.lexically_normal().string();
            }
        }
        if (auto mode = stream::parseStreamMode(options.stream_mode)) stream.encoding.mode = *mode;
        if (!options.connect.empty()) {
            const stream::HostPort address = stream::parseHostPort(options.connect);
            stream.use_demo_server = false;
            stream.settings.host = address.host;
            stream.settings.port = address.port;
        }
        if (options.stream) stream.use_demo_server = true;
        if (options.stream || !options.connect.empty()) stream.start(state);
        if (!options.expression.empty()) {
            try {
                state.compose(state.data.expressions.resolve(options.expression));
            } catch (const facs::NotationError& e) {
                state.setStatus("--expression: " + std::string(e.what()), true);
            }
        }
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
            int fb_width = 0, fb_height = 0;
            glfwGetFramebufferSize(window, &fb_width, &fb_height);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glViewport(0, 0, fb_width, fb_height);
            // The zones draw no background (ui/shell.cpp): the clear is their background.
            const ImVec4 background = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];
            glClearColor(background.x, background.y, background.z, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            ++frames;
            if (scripted && frames >= options.quit_after_frames) {
                if (!options.screenshot.empty() &&
                    !saveWindowScreenshot(options.screenshot, fb_width, fb_height)) {
                    exit_code = 1;
                }
                glfwSwapBuffers(window);
                break;
            }
            glfwSwapBuffers(window);
        }
        if (scripted)
            if (const auto* viewport = dynamic_cast<const ViewportPanel*>(shell.find("Viewport")))
                std::printf(
                    "facsimile: %d frames, the face drawn %llu times (when what it shows "
                    "changed; %llu of them quick, without multisampling, while it moved)\n",
                    frames, static_cast<unsigned long long>(viewport->faceDraws()),
                    static_cast<unsigned long long>(viewport->quickFaceDraws()));
        // Gone from the screen before the stream's threads are waited for (at most ~0.5 s).
        glfwHideWindow(window);
        stream.stop();
        Settings settings = shell.captureSettings();
        settings.network = stream.preferences();
        glfwGetWindowSize(window, &settings.window_width, &settings.window_height);
        try {
            saveSettings(settings_file, settings);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "facsimile: the settings were not saved: %s\n", e.what());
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
