#pragma once
// Network console: the remote player's Figure 4 fields, the stream mode it offers (the paper's,
// changes or keyframes) and its silence timeout; START, STOP and RECONNECT (after a failed
// session); the connection state; a scrolling log (only the lines in view are drawn) of packets and
// control codes with a filter; and the Table 5 statistics with an export to CSV.

#include <imgui.h>

#include <cstddef>
#include <vector>

#include "ui/panel.hpp"

namespace facsimile::ui {

class StreamSession;

class NetworkPanel : public Panel {
  public:
    explicit NetworkPanel(StreamSession& session) : session_(session) { zone = Zone::Bottom; }
    const char* title() const override { return "Network"; }
    void draw(SuiteState& state) override;

  private:
    void drawSettings(SuiteState& state);
    void drawStreamMode();
    void drawLog();
    void drawStatistics(SuiteState& state);
    StreamSession& session_;
    char host_[128] = "127.0.0.1";
    char subject_[256] = "";  ///< sources that take a subject (nats)
    char demo_source_[512] = "";
    bool fields_loaded_ = false;
    ImGuiTextFilter filter_;
    std::vector<std::size_t> shown_;  ///< log lines that pass the filter, this frame
    bool auto_scroll_ = true;
    char csv_path_[512] = "table5.csv";
};

}  // namespace facsimile::ui
