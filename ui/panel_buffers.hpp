#pragma once
// Buffer visualiser: Receiver and Playout fill against capacity with the threshold line, pause and
// resume marks, player_buffer_state, current_frame_state and interpolation progress, and a
// timeline of both fill levels over the last minute.

#include "ui/panel.hpp"

namespace facsimile::ui {

class StreamSession;

class BuffersPanel : public Panel {
public:
    explicit BuffersPanel(StreamSession& session) : session_(session) { zone = Zone::Bottom; }
    const char* title() const override { return "Buffers"; }
    void draw(SuiteState& state) override;

private:
    StreamSession& session_;
};

}  // namespace facsimile::ui
