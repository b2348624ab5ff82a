// The AU library loader, against the shipped rig's channels. A library that loads must save to
// text that loads back, and saving what was loaded must not change it (the file is stable).

#include <filesystem>
#include <string>

#include "face/rig.hpp"
#include "facs/channel_set.hpp"
#include "facs/library.hpp"
#include "fuzz_support.hpp"

using namespace facsimile;

namespace {

const facs::ChannelSet& channels() {
    static const facs::ChannelSet set =
        facs::fromRig(face::Rig::load(std::filesystem::path(fuzz::kDataDir) / "face/rig.json"));
    return set;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    facs::AuLibrary library;
    try {
        library = facs::AuLibrary::parse(fuzz::asText(data, size), "fuzz.json", channels());
    } catch (const facs::LibraryError& error) {
        FUZZ_CHECK(std::string_view(error.what()).substr(0, 11) == "fuzz.json: ");
        return 0;
    }
    for (const facs::AuEntry* entry : library.list()) {
        FUZZ_CHECK(!entry->key.empty());
        for (const auto& [channel, value] : entry->muscles) {
            const facs::ChannelRange* range = channels().find(channel);
            FUZZ_CHECK(range != nullptr);
            FUZZ_CHECK(value != 0.0f);  // only non-zero activations are stored
            FUZZ_CHECK(range->contains(value));
        }
    }
    const std::string saved = library.toJson();
    facs::AuLibrary reloaded;
    try {
        reloaded = facs::AuLibrary::parse(saved, "saved.json", channels());
    } catch (const facs::LibraryError& error) {
        std::fprintf(stderr, "a saved library does not load: %s\n", error.what());
        std::abort();
    }
    FUZZ_CHECK(reloaded.size() == library.size());
    FUZZ_CHECK(reloaded.toJson() == saved);
    return 0;
}
