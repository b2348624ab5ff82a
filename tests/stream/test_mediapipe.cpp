// MediaPipe blendshapes in: lines in the Face Landmarker's own result form (Python's and
// JavaScript's spelling), every refused line, a recording served by its timestamps, and the live
// reader on a pipe standing in for standard input.

#include <doctest/doctest.h>
#include <unistd.h>

#include <map>
#include <sstream>
#include <string>

#include "net_fixture.hpp"
#include "stream/arkit_mapping.hpp"
#include "stream/mediapipe.hpp"
#include "stream/mediapipe_receiver.hpp"

using namespace net_fixture;
using namespace facsimile;

namespace {

/// One result line as a landmarker script would print it (Python's dataclass field names).
std::string resultLine(double timestamp_ms, const std::map<std::string, float>& scores,
                       bool camel_case = false) {
    std::string categories;
    int index = 0;
    for (std::string_view name : stream::mediaPipeBlendshapeNames()) {
        const auto found = scores.find(std::string(name));
        const float score = found == scores.end() ? 0.0f : found->second;
        if (!categories.empty()) categories += ",";
        if (camel_case)
            categories += "{\"index\":" + std::to_string(index) +
                          ",\"score\":" + std::to_string(score) + ",\"categoryName\":\"" +
                          std::string(name) + "\",\"displayName\":\"\"}";
        else
            categories += "{\"index\":" + std::to_string(index) +
                          ",\"score\":" + std::to_string(score) + ",\"category_name\":\"" +
                          std::string(name) + "\",\"display_name\":\"\"}";
        ++index;
    }
    if (camel_case)
        return "{\"timestampMs\":" + std::to_string(timestamp_ms) +
               ",\"faceBlendshapes\":[{\"categories\":[" + categories +
               "],\"headIndex\":-1,\"headName\":\"\"}]}";
    return "{\"timestamp_ms\":" + std::to_string(timestamp_ms) + ",\"face_blendshapes\":[[" +
           categories + "]]}";
}

std::string refusal(const std::string& line) {
    try {
        stream::decodeMediaPipeLine(line);
    } catch (const stream::MediaPipeError& error) {
        return error.what();
    }
    return "accepted";
}

}  // namespace

TEST_CASE("mediapipe: the 52 categories in the landmarker's order, no tongueOut") {
    const auto& names = stream::mediaPipeBlendshapeNames();
    CHECK(names[0] == "_neutral");
    CHECK(names[9] == "eyeBlinkLeft");
    CHECK(names[25] == "jawOpen");
    CHECK(names[51] == "noseSneerRight");
    for (std::string_view name : names) CHECK(name != "tongueOut");
    // Every one but _neutral has a row in the ARKit mapping.
    const stream::ArkitMapping mapping = stream::ArkitMapping::loadShipped();
    for (std::size_t i = 1; i < names.size(); ++i) CHECK_MESSAGE(mapping.find(names[i]), names[i]);
}

TEST_CASE("mediapipe: a result line in either spelling becomes the same AU set") {
    const stream::ArkitMapping mapping = stream::ArkitMapping::loadShipped();
    const std::map<std::string, float> scores{{"_neutral", 0.9f},
                                              {"mouthSmileLeft", 0.62f},
                                              {"mouthSmileRight", 0.62f},
                                              {"eyeBlinkRight", 0.8f},
                                              {"jawOpen", 0.03f}};
    for (bool camel : {false, true}) {
        CAPTURE(camel);
        const stream::MediaPipeFrame frame =
            stream::decodeMediaPipeLine(resultLine(1500.0, scores, camel));
        CHECK(frame.face);
        CHECK(frame.timestamp_ms == 1500.0);
        CHECK(frame.scores.size() == 52);
        CHECK(facs::formatPacket(stream::mediaPipeExpression(frame, mapping)) == "{12:0.62,R43D}");
    }
    const stream::MediaPipeFrame none =
        stream::decodeMediaPipeLine(R"({"timestamp_ms": 40, "face_blendshapes": []})");
    CHECK_FALSE(none.face);
}

TEST_CASE("mediapipe: every bad line is refused with its reason") {
    const std::string good = resultLine(0.0, {});
    CHECK(refusal(good) == "accepted");
    CHECK(refusal("{\"timestamp_ms\": 1, ") == "not JSON");
    CHECK(refusal("[1, 2]") == "not a JSON object");
    CHECK(refusal(R"({"face_blendshapes": []})") == "no 'timestamp_ms' number");
    CHECK(refusal(R"({"timestamp_ms": -5, "face_blendshapes": []})") ==
          "'timestamp_ms' must be a time of 0 or more");
    CHECK(refusal(R"({"timestamp_ms": 5})") == "no 'face_blendshapes' list");
    CHECK(refusal(R"({"timestamp_ms": 5, "face_blendshapes": [7]})") ==
          "the first face is not a list of categories");
    CHECK(refusal(R"({"timestamp_ms": 5, "face_blendshapes": [[{"category_name": "jawOpen",
          "score": 0.5}]]})") == "the face has 1 categories; the Face Landmarker gives 52");
    CHECK(refusal(R"({"timestamp_ms": 5, "face_blendshapes": [[{"category_name": "tongueOut",
          "score": 0.5}]]})") == "category 0: 'tongueOut' is not a MediaPipe blendshape");
    CHECK(refusal(R"({"timestamp_ms": 5, "face_blendshapes": [[{"score": 0.5}]]})") ==
          "category 0: no 'category_name'");
    CHECK(refusal(R"({"timestamp_ms": 5, "face_blendshapes": [[{"category_name": "jawOpen",
          "score": "high"}]]})") == "category 0: no 'score' number");
    CHECK(refusal(R"({"timestamp_ms": 5, "face_blendshapes": [[{"category_name": "jawOpen",
          "score": 0.5}, {"category_name": "jawOpen", "score": 0.5}]]})") ==
          "category 1: 'jawOpen' appears twice");
    CHECK(refusal(std::string(stream::kMaxMediaPipeLineBytes + 1, ' ')).find("over the") !=
          std::string::npos);
}

TEST_CASE("mediapipe: a recording is timed by its timestamps; no face holds the last face") {
    const stream::ArkitMapping mapping = stream::ArkitMapping::loadShipped();
    std::istringstream text(resultLine(1000.0, {{"jawOpen", 0.5f}}) + "\n\n" +
                            R"({"timestamp_ms": 1040, "face_blendshapes": []})" + "\n" +
                            resultLine(1080.0, {{"jawOpen", 0.7f}, {"eyeLookUpLeft", 0.5f}}) +
                            "\n");
    stream::CalibratedFilter filter(std::set<int>{26});
    ServerLog log;
    const stream::StreamSource source =
        stream::parseMediaPipeJsonl(text, "take.jsonl", mapping, filter, log.sink());
    REQUIRE(source.frames.size() == 2);
    CHECK(source.frames[0].packet == "{26:0.5}");
    CHECK(source.frames[0].seconds == 0.0);
    CHECK(source.frames[1].packet == "{26:0.7}");
    CHECK(source.frames[1].seconds == doctest::Approx(0.08));
    CHECK(source.frames[1].line == 4);
    CHECK(source.neutral_frames == 1);
    CHECK(log.contains("take.jsonl: AU 63 is not calibrated"));

    std::istringstream backwards(resultLine(50.0, {}) + "\n" + resultLine(10.0, {}) + "\n");
    CHECK_THROWS_WITH_AS(stream::parseMediaPipeJsonl(backwards, "b.jsonl", mapping, filter, {}),
                         "b.jsonl:2: timestamp_ms 10 goes back in time", stream::SourceError);
    std::istringstream bad(resultLine(50.0, {}) + "\n{}\n");
    CHECK_THROWS_WITH_AS(stream::parseMediaPipeJsonl(bad, "c.jsonl", mapping, filter, {}),
                         "c.jsonl:2: no 'timestamp_ms' number", stream::SourceError);
}

TEST_CASE(
    "mediapipe: the live reader takes lines as they come, cut anywhere, and survives bad ones") {
    int pipe_ends[2];
    REQUIRE(::pipe(pipe_ends) == 0);
    auto write_all = [&](const std::string& bytes) {
        REQUIRE(::write(pipe_ends[1], bytes.data(), bytes.size()) ==
                static_cast<ssize_t>(bytes.size()));
    };
    ServerLog log;
    stream::MediaPipeReceiver receiver(pipe_ends[0], "stdin", stream::ArkitMapping::loadShipped(),
                                       stream::CalibratedFilter(), log.sink());
    receiver.start();
    stream::ServerSettings settings;
    settings.window = 8;
    auto server_owner = startLiveServer(receiver.feed(), log, settings);
    stream::Server& server = *server_owner;
    auto peer = RawPeer::connect(server.port());
    REQUIRE(eventually([&] { return receiver.feed()->cursorsOpened() == 1; }));

    // A line in two writes: nothing until its newline.
    const std::string first = resultLine(0.0, {{"browInnerUp", 0.4f}});
    write_all(first.substr(0, 100));
    write_all(first.substr(100) + "\n");
    CHECK(peer->readPacket() == "{1B}");
    write_all("not json\n");
    write_all(R"({"timestamp_ms": 20, "face_blendshapes": []})"
              "\n");
    REQUIRE(eventually([&] { return receiver.counters().no_face == 1; }));
    CHECK(receiver.counters().malformed == 1);
    CHECK(log.contains("stdin:2: line refused: not JSON"));
    CHECK(receiver.counters().faces == 1);
    write_all(resultLine(40.0, {{"cheekPuff", 1.0f}}) + "\n");
    CHECK(peer->readPacket() == "{34}");
    // The end of the input ends the stream.
    ::close(pipe_ends[1]);
    REQUIRE(peer->send("{1}{1}"));
    CHECK(peer->readPacket() == "{-2}");
    CHECK(log.waitFor("stdin: end of input after 4 lines"));
    server.stop();
    receiver.stop();
    ::close(pipe_ends[0]);
}
