#pragma once
// The suite's shell: menus, dock zones with tabs, floating panels, splitters, the status bar,
// keyboard shortcuts and the path prompts of the File menu. It draws with Dear ImGui only (no
// GLFW, no OpenGL), so it runs in a headless ImGui context in tests; the window and GL live in
// suite.cpp.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ui/layout.hpp"
#include "ui/panel.hpp"
#include "ui/settings.hpp"

namespace facsimile::ui {

struct SuiteState;
class ViewportPanel;

struct ShellHooks {
    std::function<void()> quit;                   ///< close the window
    std::function<void(float)> set_ui_scale;      ///< rebuild fonts at this scale
    std::function<float()> ui_scale;              ///< the scale in use
    std::function<void()> before_frame;           ///< e.g. advance the remote player
};

class Shell {
public:
    /// `state` must outlive the shell. Panels are drawn in the order given (tabs, View menu).
    Shell(SuiteState& state, std::vector<std::unique_ptr<Panel>> panels, ShellHooks hooks);
    ~Shell();

    /// Draws one frame of the whole suite (between ImGui::NewFrame and ImGui::Render).
    void frame();

    /// The user asked to close the window: true when it may close now; false when unsaved
    /// changes first need an answer (the shell then asks).
    bool allowClose();

    Panel* find(const std::string& title);
    void movePanel(const std::string& title, Zone zone);
    void floatPanel(const std::string& title, bool floating);
    /// The default layout of a new user: viewport in the middle, Muscles and AU Library left,
    /// Expression and Blender/Mixer right, Network and Buffers at the bottom.
    void resetLayout();

    void applySettings(const Settings& settings);
    Settings captureSettings() const;
    /// The zone window a panel was last drawn into ("##zone-left", or its own title if floating).
    std::string lastDrawnIn(const std::string& title) const;

    void openLibraryDialog();
    void saveLibrary();

private:
    struct PathPrompt;
    void drawMenuBar();
    void drawZone(Zone zone, const Rect& rect);
    void drawFloating(Panel& panel);
    void drawPanel(Panel& panel, const char* window);
    void panelMenu(Panel& panel);
    void drawSplitter(const char* id, const Rect& rect, float& size, float sign, bool vertical);
    void drawStatusBar(const Rect& rect);
    void drawQuitGuard();
    void drawShortcutsWindow();
    void drawPrompt();
    void handleShortcuts();
    void prompt(std::string title, std::string initial, std::function<void(const std::string&)> action);
    ViewportPanel* viewport();

    SuiteState& state_;
    std::vector<std::unique_ptr<Panel>> panels_;
    std::vector<Zone> default_zones_;
    ShellHooks hooks_;
    LayoutState layout_state_;
    Settings settings_;  ///< what the shell does not own elsewhere: recent files, window size
    std::unique_ptr<PathPrompt> prompt_;
    std::vector<std::pair<std::string, std::string>> drawn_in_;
    bool confirm_quit_ = false;
    bool discard_confirmed_ = false;
    bool show_shortcuts_ = false;
    float pending_scale_ = 0.0f;
};

}  // namespace facsimile::ui
