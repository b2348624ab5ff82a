// The suite's network session per GUI frame, headless (no window, no GL): what the Network and
// Buffers panels cost with a full log (1,000 lines) while a stream runs, copying the player's
// state the old way (a full snapshot every frame, every log line formatted) and the new way
// (Player::refresh copies what changed; the log is clipped to the lines in view), and the longest
// frame during STOP, START and RECONNECT against a blocking stop. Figures: docs/benchmarks.md.
//
//   bench_session [--smoke]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "face/face_model.hpp"
#include "stream/player.hpp"
#include "stream/server.hpp"
#include "stream/source.hpp"
#include "ui/imgui_harness.hpp"
#include "ui/panel_buffers.hpp"
#include "ui/panel_network.hpp"
#include "ui/stream_session.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;
using Clock = std::chrono::steady_clock;

namespace {

struct Stats {
    double mean_ms{0}, p50_ms{0}, max_ms{0};
};

Stats statsOf(std::vector<double> ms) {
    Stats s;
    if (ms.empty()) return s;
    std::sort(ms.begin(), ms.end());
    for (double v : ms) s.mean_ms += v;
    s.mean_ms /= static_cast<double>(ms.size());
    s.p50_ms = ms[ms.size() / 2];
    s.max_ms = ms.back();
    return s;
}

double msSince(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void print(const char* what, const Stats& s) {
    std::printf("%-58s mean %8.3f ms  p50 %8.3f ms  max %8.3f ms\n", what, s.mean_ms, s.p50_ms,
                s.max_ms);
}

/// The log as the panel drew it before: every line formatted and drawn, each frame.
void drawWholeLog(const stream::PlayerSnapshot& snap) {
    ImGui::BeginChild("##oldlog", ImVec2(0, 300), true);
    for (const auto& entry : snap.log) {
        const char* arrow = entry.direction == stream::LogDirection::Received ? "<-"
                            : entry.direction == stream::LogDirection::Sent   ? "->"
                                                                              : "  ";
        char line[64];
        std::snprintf(line, sizeof line, "%8.3f %s ", entry.seconds, arrow);
        std::string text = line + entry.text;
        ImGui::TextUnformatted(text.c_str());
    }
    ImGui::EndChild();
}

std::unique_ptr<stream::Server> loopingServer(std::uint16_t port = 0) {
    stream::ServerSettings settings;
    settings.host = "127.0.0.1";
    settings.port = port;
    settings.loop = true;
    settings.rate_hz = 2000.0;
    auto server = std::make_unique<stream::Server>(
        stream::parseScript("1+2\n12\n26\n5+12\n", "bench script", nullptr), settings);
    server->start();
    return server;
}

}  // namespace

int main(int argc, char** argv) {
    const bool smoke = argc > 1 && std::strcmp(argv[1], "--smoke") == 0;
    const int frames = smoke ? 20 : 600;
    const face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    ui::SuiteState state(model, facs::ShippedData::load());
    test::ImGuiHarness harness(ImVec2(1400, 900));

    // ---- a full log while streaming ----------------------------------------------------------
    auto server = loopingServer();
    ui::StreamSession session;
    session.use_demo_server = false;
    session.settings.port = server->port();
    session.settings.speed_ms = 1;
    if (!session.start(state)) return 1;
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    while (session.snapshot().log_dropped == 0 && Clock::now() < deadline) {
        session.update(state);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::printf("log: %zu lines kept, %llu dropped\n", session.snapshot().log.size(),
                static_cast<unsigned long long>(session.snapshot().log_dropped));
    ui::NetworkPanel network(session);
    ui::BuffersPanel buffers(session);

    // The same player's state, copied the old way and the new way, with the stream running.
    {
        stream::ManualClock still;
        stream::PlayerSettings settings;
        settings.port = server->port();
        settings.speed_ms = 1;
        settings.use_rules = false;
        stream::Player player(settings, {state.library, std::nullopt, std::nullopt}, still);
        player.start();
        while (player.snapshot().log_dropped == 0 && Clock::now() < deadline) {
            still.advance(std::chrono::milliseconds(1));
            player.update();
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        std::vector<double> full, incremental;
        stream::PlayerSnapshot kept;
        for (int i = 0; i < frames; ++i) {
            still.advance(std::chrono::milliseconds(1));
            player.update();
            auto start = Clock::now();
            stream::PlayerSnapshot copy = player.snapshot();
            full.push_back(msSince(start));
            start = Clock::now();
            player.refresh(kept);
            incremental.push_back(msSince(start));
            std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
        print("player state per frame, full snapshot() (before)", statsOf(full));
        print("player state per frame, refresh() (after)", statsOf(incremental));
        player.stop();
    }

    std::vector<double> before, after, log_before, log_after;
    for (int i = 0; i < frames; ++i) {
        auto start = Clock::now();
        session.update(state);
        harness.frame([&] {
            network.draw(state);
            buffers.draw(state);
        });
        after.push_back(msSince(start));
        start = Clock::now();
        harness.frame([&] { drawWholeLog(session.snapshot()); });
        log_before.push_back(msSince(start));
    }
    print("suite frame: session update + Network (Log) + Buffers (after)", statsOf(after));
    print("the log drawn whole, every line formatted (before, alone)", statsOf(log_before));

    // ---- STOP, START, RECONNECT: the longest frame ---------------------------------------------
    auto longestFrame = [&](const std::function<void()>& action) {
        double longest = 0.0;
        auto start = Clock::now();
        action();
        session.update(state);
        harness.frame([&] { network.draw(state); });
        longest = msSince(start);
        for (int i = 0; i < 60; ++i) {
            start = Clock::now();
            session.update(state);
            harness.frame([&] { network.draw(state); });
            longest = std::max(longest, msSince(start));
        }
        return longest;
    };
    std::printf("longest frame during STOP      %8.3f ms\n", longestFrame([&] { session.stop(); }));
    std::printf("longest frame during START     %8.3f ms\n",
                longestFrame([&] { session.start(state); }));
    // RECONNECT: the server dies, then comes back on its port.
    const std::uint16_t port = server->port();
    server->stop();
    while (!session.canReconnect() && Clock::now() < deadline + std::chrono::seconds(30))
        session.update(state);
    server = loopingServer(port);
    std::printf("longest frame during RECONNECT %8.3f ms\n",
                longestFrame([&] { session.reconnect(state); }));
    // Before: the stop joined the reader on the UI thread.
    {
        stream::SteadyClock steady;
        stream::PlayerSettings settings;
        settings.port = server->port();
        settings.use_rules = false;
        stream::Player player(settings, {state.library, std::nullopt, std::nullopt}, steady);
        player.start();
        while (player.snapshot().counters.packets_received < 5 &&
               Clock::now() < deadline + std::chrono::seconds(60))
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        const auto start = Clock::now();
        player.stop();
        std::printf("a blocking stop (before: STOP joined the reader)  %8.3f ms\n", msSince(start));
    }
    session.stop();
    return 0;
}
