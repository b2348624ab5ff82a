#include "facs/shipped_data.hpp"

#include "face/data_paths.hpp"

namespace facsimile::facs {

std::filesystem::path defaultLibraryPath() { return face::dataDirectory() / "au_library.json"; }
std::filesystem::path defaultRulesPath() { return face::dataDirectory() / "facs" / "cooccurrence.json"; }
std::filesystem::path defaultCataloguePath() { return face::dataDirectory() / "facs" / "au_catalogue.json"; }
std::filesystem::path defaultExpressionsPath() { return face::dataDirectory() / "expressions.json"; }

ShippedData ShippedData::load() {
    return ShippedData{AuCatalogue::load(defaultCataloguePath()), Blender::load(defaultRulesPath()),
                       ExpressionSet::load(defaultExpressionsPath())};
}

}  // namespace facsimile::facs
