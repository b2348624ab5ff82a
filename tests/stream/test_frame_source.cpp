// The server's frame cursor: a live source that says "not yet" drives `serve` frame by frame,
// and the extensions' encoders, taking AU sets as they come, send the same bytes as for the
// recording of the same frames.

#include <doctest/doctest.h>

#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "net_fixture.hpp"
#include "stream/frame_source.hpp"

using namespace net_fixture;
using namespace facsimile;

namespace {

/// A live feed: frames arrive when the test adds them; each cursor reads every frame added.
class LiveFeed final : public stream::FrameSource {
  public:
    explicit LiveFeed(bool timed) : timed_(timed) {}

    const std::string& origin() const override { return origin_; }
    bool timed() const override { return timed_; }
    std::optional<std::size_t> frameCount() const override { return std::nullopt; }
    std::unique_ptr<stream::FrameCursor> open() const override {
        return std::make_unique<Cursor>(state_);
    }
    void setWake(std::function<void()> wake) override {
        std::lock_guard lock(state_->mutex);
        state_->wake = std::move(wake);
    }

    void add(std::string packet, double seconds) {
        std::function<void()> wake;
        {
            std::lock_guard lock(state_->mutex);
            state_->frames.push_back({std::move(packet), seconds, 0});
            wake = state_->wake;
        }
        if (wake) wake();
    }
    void end() {
        std::function<void()> wake;
        {
            std::lock_guard lock(state_->mutex);
            state_->ended = true;
            wake = state_->wake;
        }
        if (wake) wake();
    }
    std::size_t cursorsOpened() const {
        std::lock_guard lock(state_->mutex);
        return state_->opened;
    }

  private:
    struct State {
        std::mutex mutex;
        std::vector<stream::SourceFrame> frames;
        bool ended = false;
        std::function<void()> wake;
        std::size_t opened = 0;
    };
    class Cursor final : public stream::FrameCursor {
      public:
        explicit Cursor(std::shared_ptr<State> state) : state_(std::move(state)) {
            std::lock_guard lock(state_->mutex);
            ++state_->opened;
        }
        Status next(stream::SourceFrame& frame) override {
            std::lock_guard lock(state_->mutex);
            if (index_ < state_->frames.size()) {
                frame = state_->frames[index_++];
                return Status::Frame;
            }
            return state_->ended ? Status::End : Status::NotYet;
        }

      private:
        std::shared_ptr<State> state_;
        std::size_t index_ = 0;
    };

    const bool timed_;
    const std::string origin_ = "live feed";
    std::shared_ptr<State> state_ = std::make_shared<State>();
};

}  // namespace

TEST_CASE("a live source drives the server frame by frame, and its end ends the stream") {
    auto feed = std::make_shared<LiveFeed>(false);
    ServerLog log;
    stream::ServerSettings settings;
    settings.host = "127.0.0.1";
    settings.port = 0;
    stream::Server server(feed, settings, log.sink());
    server.start();
    auto peer = RawPeer::connect(server.port());
    // Connected, and nothing to send yet: the cursor said "not yet".
    REQUIRE(eventually([&] { return feed->cursorsOpened() == 1; }));
    REQUIRE(clientStatus(server, 1));
    CHECK(clientStatus(server, 1)->packets_sent == 0);

    feed->add("{12}", 0.0);
    CHECK(peer->readPacket() == "{12}");
    REQUIRE(peer->send("{1}"));
    feed->add("{5,26}", 0.0);
    CHECK(peer->readPacket() == "{5,26}");
    REQUIRE(peer->send("{1}"));
    REQUIRE(eventually([&] { return clientStatus(server, 1)->packets_acknowledged == 2; }));
    CHECK(clientStatus(server, 1)->packets_sent == 2);
    feed->end();
    CHECK(peer->readPacket() == "{-2}");
    CHECK(log.waitFor("end of transmission after 2 packets"));
    // A live source has no length: the log does not claim one.
    CHECK_FALSE(log.contains(" of 2 packets"));
}

TEST_CASE("the encoders take a live feed's frames as they come: the bytes of the recording") {
    // The same 24 timed frames, as a recording and as a live feed; AU 26 and L12 appear only
    // late, so the live encoder meets them as new channels.
    std::string script;
    std::vector<std::pair<std::string, double>> frames;
    for (int i = 0; i < 24; ++i) {
        std::string packet = "{1:0." + std::to_string(10 + 3 * i);
        if (i >= 10) packet += ",L12:0." + std::to_string(20 + 2 * (i % 5));
        if (i >= 16) packet += ",26:0." + std::to_string(50 + i);
        packet += "}";
        frames.emplace_back(packet, 0.004 * i);
    }
    // The first frame is there when the client connects (so it goes as a paper packet before
    // the hello is read, as with the recording); `feed_it` delivers the rest after the hello.
    auto serveOnce = [&](const std::shared_ptr<stream::FrameSource>& source,
                         const std::function<void()>& feed_it, stream::StreamMode mode) {
        ServerLog log;
        stream::ServerSettings settings;
        settings.host = "127.0.0.1";
        settings.port = 0;
        settings.encoding.mode = mode;
        stream::Server server(source, settings, log.sink());
        server.start();
        auto peer = RawPeer::connect(server.port());
        REQUIRE(peer->send(std::string("{?") + std::string(stream::streamModeName(mode)) + "}"));
        feed_it();
        return peer->readToEnd();
    };
    for (const stream::StreamMode mode :
         {stream::StreamMode::Changes, stream::StreamMode::Keyframes}) {
        CAPTURE(stream::streamModeName(mode));
        stream::StreamSource recording;
        recording.origin = "recording";
        recording.timed = true;
        recording.kind = stream::SourceKind::OpenFace;
        for (const auto& [packet, seconds] : frames)
            recording.frames.push_back({packet, seconds, 1});
        const std::string recorded = serveOnce(
            std::make_shared<stream::RecordedSource>(recording), [] {}, mode);
        auto feed = std::make_shared<LiveFeed>(true);
        feed->add(frames.front().first, frames.front().second);
        const std::string live = serveOnce(
            feed,
            [&] {
                for (std::size_t i = 1; i < frames.size(); ++i)
                    feed->add(frames[i].first, frames[i].second);
                feed->end();
            },
            mode);
        CHECK(recorded.find("{@") != std::string::npos);   // timed frames were sent
        CHECK(recorded.find("26:") != std::string::npos);  // the late channel too
        CHECK(live == recorded);
    }
}
