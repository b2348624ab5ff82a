// The co-occurrence rules loader (data/facs/cooccurrence.json), then the rules applied to a few
// AU sets with the shipped library: rules from a file must neither crash nor hang the blender.

#include <filesystem>
#include <string>

#include "face/rig.hpp"
#include "facs/blender.hpp"
#include "facs/channel_set.hpp"
#include "facs/library.hpp"
#include "fuzz_support.hpp"

using namespace facsimile;

namespace {

const facs::AuLibrary& library() {
    static const facs::AuLibrary shipped = [] {
        const std::filesystem::path data(fuzz::kDataDir);
        return facs::AuLibrary::load(data / "au_library.json",
                                     facs::fromRig(face::Rig::load(data / "face/rig.json")));
    }();
    return shipped;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    facs::Blender blender;
    try {
        blender = facs::Blender::parse(fuzz::asText(data, size), "fuzz.json");
    } catch (const facs::RulesError& error) {
        FUZZ_CHECK(std::string_view(error.what()).substr(0, 11) == "fuzz.json: ");
        return 0;
    }
    for (const char* text :
         {"1+2+4+5+6+7+9+10+12+14+15+17+20+23+25+26+27", "1+4+15", "L12:0.3+R12C+6", "{}"}) {
        const facs::Expression input = facs::parseExpression(text);
        const facs::BlendResult result = blender.apply(input, &library());
        for (const facs::AuActivation& unit : result.output.units)
            FUZZ_CHECK(unit.intensity >= 0.0f && unit.intensity <= 1.0f);
    }
    return 0;
}
