// The rig loader (data/face/rig.json). A rig that loads keeps the promises of face/rig.hpp:
// uniquely named channels whose range contains the rest pose, finite geometry, unit directions.

#include <cmath>
#include <glm/geometric.hpp>
#include <set>
#include <string>

#include "face/rig.hpp"
#include "fuzz_support.hpp"

using namespace facsimile;

namespace {

bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool unit(const glm::vec3& v) {
    return finite(v) && std::abs(glm::length(v) - 1.0f) < 1e-3f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    face::Rig rig;
    try {
        rig = face::Rig::parse(fuzz::asText(data, size), "fuzz.json");
    } catch (const face::RigError& error) {
        FUZZ_CHECK(std::string_view(error.what()).substr(0, 11) == "fuzz.json: ");
        return 0;
    }
    FUZZ_CHECK(rig.channelCount() > 0);
    std::set<std::string> names;
    for (const face::Channel& channel : rig.channels()) {
        FUZZ_CHECK(!channel.name.empty());
        FUZZ_CHECK(names.insert(channel.name).second);
        FUZZ_CHECK(rig.channelIndex(channel.name).has_value());
        FUZZ_CHECK(std::isfinite(channel.min_value) && std::isfinite(channel.max_value));
        FUZZ_CHECK(channel.min_value < channel.max_value);
        FUZZ_CHECK(channel.min_value <= 0.0f && channel.max_value >= 0.0f);
        switch (channel.kind) {
            case face::ChannelKind::Linear:
                FUZZ_CHECK(finite(channel.linear.head) && finite(channel.linear.tail));
                FUZZ_CHECK(channel.linear.fall_start < channel.linear.fall_end);
                FUZZ_CHECK(std::isfinite(channel.linear.strength));
                break;
            case face::ChannelKind::Sphincter:
                FUZZ_CHECK(unit(channel.sphincter.major_axis));
                FUZZ_CHECK(unit(channel.sphincter.normal));
                break;
            case face::ChannelKind::Sheet:
                FUZZ_CHECK(unit(channel.sheet.pull));
                break;
            case face::ChannelKind::Jaw:
                FUZZ_CHECK(unit(channel.jaw.axis));
                FUZZ_CHECK(channel.jaw.mouth_line_x.size() == channel.jaw.mouth_line_y.size());
                for (int vertex : channel.jaw.follow_vertices) FUZZ_CHECK(vertex >= 0);
                for (int vertex : channel.jaw.anchor_vertices) FUZZ_CHECK(vertex >= 0);
                break;
            case face::ChannelKind::Head:
            case face::ChannelKind::Eyes:
                FUZZ_CHECK(std::isfinite(channel.motion.amount) && channel.motion.amount != 0.0f);
                FUZZ_CHECK(channel.min_value >= 0.0f);
                break;
        }
    }
    for (const auto& [name, vertex] : rig.landmarks()) FUZZ_CHECK(vertex >= 0);
    return 0;
}
