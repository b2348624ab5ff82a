#pragma once
// The FACS action-unit catalogue: every code in 1..64 with its FACS name, its face region and
// the muscle FACS gives as its basis. Read from data/facs/au_catalogue.json. Immutable after
// loading; safe to share between threads.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "facs/au_key.hpp"
#include "facs/errors.hpp"

namespace facsimile::facs {

struct CatalogueEntry {
    int au{0};
    std::string name;     ///< FACS name, e.g. "Lip Corner Puller"
    std::string group;    ///< one of catalogueGroups(), e.g. "lower face"
    std::string muscles;  ///< muscular basis in words; empty where FACS names none
    std::string note;     ///< e.g. other names in use
};

/// The groups an entry may belong to, in display order.
const std::vector<std::string>& catalogueGroups();

class AuCatalogue {
  public:
    static constexpr std::string_view kFormat = "facsimile.au-catalogue";
    static constexpr int kVersion = 1;

    /// Reads and validates a catalogue. The file must list exactly the FACS codes. Throws
    /// CatalogueError naming the file and the field.
    static AuCatalogue load(const std::filesystem::path& path);
    /// As load, from text; `origin` names the source in messages.
    static AuCatalogue parse(std::string_view json_text, const std::string& origin);

    /// Entries in ascending AU order.
    const std::vector<CatalogueEntry>& entries() const { return entries_; }
    /// The entry for a code, or nullptr for a number that is not a FACS code.
    const CatalogueEntry* find(int au) const;
    /// "Lip Corner Puller" for 12; "Inner Brow Raiser + Brow Lowerer" for 1+4; "AU n" if unknown.
    std::string nameOf(const AuKey& key) const;

  private:
    std::vector<CatalogueEntry> entries_;
};

}  // namespace facsimile::facs
