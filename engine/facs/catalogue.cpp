#include "facs/catalogue.hpp"

#include <algorithm>

#include "facs/json_support.hpp"

namespace facsimile::facs {

using detail::Json;

const std::vector<std::string>& catalogueGroups() {
    static const std::vector<std::string> groups{"upper face",    "lower face",    "eyelids",
                                                 "miscellaneous", "head position", "eye position"};
    return groups;
}

AuCatalogue AuCatalogue::load(const std::filesystem::path& path) {
    return parse(detail::readTextFile<CatalogueError>(path), path.string());
}

AuCatalogue AuCatalogue::parse(std::string_view json_text, const std::string& origin) {
    const Json root = detail::parseJson<CatalogueError>(json_text, origin);
    detail::checkHeader<CatalogueError>(root, origin, kFormat, kVersion);
    detail::checkFields<CatalogueError>(root, origin, "",
                                        {"format", "version", "source", "note", "units"});
    const auto units = root.find("units");
    if (units == root.end()) throw CatalogueError(origin + ": units: missing");
    if (!units->is_object())
        throw CatalogueError(origin + ": " + detail::typeMessage("units", "an object", *units));

    AuCatalogue catalogue;
    for (auto it = units->begin(); it != units->end(); ++it) {
        const std::string path = detail::keyPath("units", it.key());
        std::string reason;
        const std::optional<AuKey> key = AuKey::parse(it.key(), &reason);
        if (!key) throw CatalogueError(origin + ": " + path + ": " + reason);
        if (key->isCombination())
            throw CatalogueError(origin + ": " + path +
                                 ": the catalogue lists single AUs, not combinations");
        const Json& unit = it.value();
        if (!unit.is_object())
            throw CatalogueError(origin + ": " + detail::typeMessage(path, "an object", unit));
        detail::checkFields<CatalogueError>(unit, origin, path,
                                            {"name", "group", "muscles", "note"});

        CatalogueEntry entry;
        entry.au = key->au();
        entry.name = detail::optionalString<CatalogueError>(unit, origin, path, "name");
        if (entry.name.empty())
            throw CatalogueError(origin + ": " + detail::fieldPath(path, "name") +
                                 ": missing or empty");
        entry.group = detail::optionalString<CatalogueError>(unit, origin, path, "group");
        const auto& groups = catalogueGroups();
        if (std::find(groups.begin(), groups.end(), entry.group) == groups.end()) {
            std::string list;
            for (const std::string& group : groups) list += (list.empty() ? "" : ", ") + group;
            throw CatalogueError(origin + ": " + detail::fieldPath(path, "group") + ": " +
                                 detail::jsonQuoted(entry.group) + " is not one of " + list);
        }
        entry.muscles = detail::optionalString<CatalogueError>(unit, origin, path, "muscles");
        entry.note = detail::optionalString<CatalogueError>(unit, origin, path, "note");
        catalogue.entries_.push_back(std::move(entry));
    }
    std::sort(catalogue.entries_.begin(), catalogue.entries_.end(),
              [](const CatalogueEntry& a, const CatalogueEntry& b) { return a.au < b.au; });
    for (int au : allFacsCodes())
        if (!catalogue.find(au))
            throw CatalogueError(origin + ": units: AU " + std::to_string(au) + " is missing");
    return catalogue;
}

const CatalogueEntry* AuCatalogue::find(int au) const {
    const auto it = std::lower_bound(entries_.begin(), entries_.end(), au,
                                     [](const CatalogueEntry& e, int code) { return e.au < code; });
    return it != entries_.end() && it->au == au ? &*it : nullptr;
}

std::string AuCatalogue::nameOf(const AuKey& key) const {
    std::string name;
    for (int part : key.parts()) {
        if (!name.empty()) name += " + ";
        const CatalogueEntry* entry = find(part);
        name += entry ? entry->name : "AU " + std::to_string(part);
    }
    return name;
}

}  // namespace facsimile::facs
