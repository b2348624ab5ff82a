#pragma once
// The FACS data the product ships in data/: catalogue, co-occurrence rules, expressions and the
// default AU library path. One place so the suite, the CLI and the player find the same files.

#include <filesystem>

#include "facs/blender.hpp"
#include "facs/catalogue.hpp"
#include "facs/expressions.hpp"
#include "facs/library.hpp"

namespace facsimile::facs {

std::filesystem::path defaultLibraryPath();     ///< data/au_library.json
std::filesystem::path defaultRulesPath();       ///< data/facs/cooccurrence.json
std::filesystem::path defaultCataloguePath();   ///< data/facs/au_catalogue.json
std::filesystem::path defaultExpressionsPath(); ///< data/expressions.json

/// The read-only shipped data, loaded together. Throws the loaders' errors (naming the file).
struct ShippedData {
    AuCatalogue catalogue;
    Blender rules;
    ExpressionSet expressions;
    static ShippedData load();
};

}  // namespace facsimile::facs
