// Fixtures shared by the FACS tests. Each test file declares what it uses from here.

#include <filesystem>
#include <string>
#include <vector>

#include "facs/channel_set.hpp"

namespace facs_test {

using facsimile::facs::ChannelRange;
using facsimile::facs::ChannelSet;

/// The channels of the shipped rig, by name and range (see engine/face/rig.hpp).
ChannelSet rigChannels() {
    std::vector<ChannelRange> channels;
    for (const char* muscle : {"Zygomatic_Major", "Angular_Depressor", "Frontalis_Inner",
                               "Frontalis_Major", "Frontalis_Outer", "Labi_Nasi", "Inner_Labi_Nasi",
                               "Lateral_Corigator", "Secondary_Frontalis"})
        for (const char* side : {"Left_", "Right_"})
            channels.push_back({std::string(side) + muscle, 0.0f, 2.0f});
    channels.push_back({"Orbicularis_Oris", 0.0f, 2.0f});
    channels.push_back({"Left_Orbicularis_Oculi", 0.0f, 1.0f});
    channels.push_back({"Right_Orbicularis_Oculi", 0.0f, 1.0f});
    channels.push_back({"Mentalis", 0.0f, 2.0f});
    channels.push_back({"Depressor_Labii_Inferioris", 0.0f, 2.0f});
    channels.push_back({"Jaw", 0.0f, 1.0f});
    for (const char* side : {"Left_", "Right_"}) {
        channels.push_back({std::string(side) + "Levator_Palpebrae", 0.0f, 1.0f});
        channels.push_back({std::string(side) + "Risorius", 0.0f, 2.0f});
        channels.push_back({std::string(side) + "Buccinator", 0.0f, 2.0f});
        channels.push_back({std::string(side) + "Levator_Anguli_Oris", 0.0f, 2.0f});
    }
    return ChannelSet(std::move(channels));
}

std::filesystem::path dataDir() {
    return FACSIMILE_TEST_DATA_DIR;
}

}  // namespace facs_test
