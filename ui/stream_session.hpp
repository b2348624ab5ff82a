#pragma once
// The suite's remote player session: the Figure 4 settings, the player, an optional local demo
// server (the six basic expressions on loopback, so START works on a fresh install), and a clock
// the user can pause (Space) without stopping the network: the reader keeps receiving and flow
// control does the rest. Main thread only; the player's own reader thread never reaches here.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stream/clock.hpp"
#include "stream/player.hpp"
#include "stream/server.hpp"

namespace facsimile::ui {

struct SuiteState;

/// Steady time that stands still while paused.
class PausableClock final : public stream::Clock {
public:
    time_point now() const override;
    void setPaused(bool paused);
    bool paused() const { return paused_; }

private:
    bool paused_ = false;
    time_point paused_at_{};
    duration paused_total_{0};
};

class StreamSession {
public:
    stream::PlayerSettings settings;
    bool use_demo_server = true;  ///< serve the six basic expressions from inside the suite
    bool demo_loop = true;

    /// Starts the demo server when asked, then the player. Problems (bad settings, a port in
    /// use) are reported in the status bar and returned as false.
    bool start(SuiteState& state);
    void stop();
    /// Pauses or resumes playback (not the connection).
    void togglePause();
    bool paused() const { return clock_.paused(); }
    bool active() const { return player_ != nullptr; }

    /// Advances playback and, while a session runs, puts the player's face on the sliders.
    void update(SuiteState& state);
    const stream::PlayerSnapshot& snapshot() const { return snapshot_; }
    /// The snapshot's connection state in words, for the status bar.
    std::string summary() const;
    std::string demoAddress() const;

private:
    PausableClock clock_;
    std::unique_ptr<stream::Server> demo_;
    std::unique_ptr<stream::Player> player_;
    stream::PlayerSnapshot snapshot_;
};

}  // namespace facsimile::ui
