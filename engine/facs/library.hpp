#pragma once
// The AU library: for each calibrated AU (or non-additive combination such as 1+4), the muscle
// activations that produce it at full intensity. File format (data/au_library.json):
//
//   {"format": "facsimile.au-library", "version": 1,
//    "units": {"12":  {"name": "Lip Corner Puller",
//                      "muscles": {"Left_Zygomatic_Major": 1.1, "Right_Zygomatic_Major": 1.1}},
//              "1+4": {"muscles": {...}}}}
//
// Keys are FACS codes or combinations (parts ascending, at least two). `muscles` maps channel
// names to activations; unnamed channels are 0. `name` and `note` are optional (the catalogue
// supplies names). An AuLibrary is a value: loading returns a new one, so a failed load never
// disturbs the library the caller already has.

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "facs/au_key.hpp"
#include "facs/channel_set.hpp"
#include "facs/errors.hpp"

namespace facsimile::facs {

struct AuEntry {
    AuKey key;
    std::string name;  ///< as recorded; may be empty
    std::string note;  ///< free text kept with the entry; may be empty
    /// Channel name -> activation at intensity 1. Only non-zero activations are stored.
    std::map<std::string, float> muscles;

    friend bool operator==(const AuEntry&, const AuEntry&) = default;
};

class AuLibrary {
  public:
    static constexpr std::string_view kFormat = "facsimile.au-library";
    static constexpr int kVersion = 1;

    /// An empty library over no channels; record() then accepts nothing.
    AuLibrary() = default;
    /// An empty library whose entries may drive `channels`.
    explicit AuLibrary(ChannelSet channels);

    /// Reads a library file and checks every activation against `channels`. Throws LibraryError
    /// naming the file, the AU key and the field, e.g.
    /// `au_library.json: units."12".muscles."Left_Zygomatic_Major": 7.0 is outside 0..2`.
    static AuLibrary load(const std::filesystem::path& path, const ChannelSet& channels);
    /// As load, from text; `origin` names the source in messages.
    static AuLibrary parse(std::string_view json_text, const std::string& origin,
                           const ChannelSet& channels);

    /// Adds or replaces an entry. Zero activations are dropped. Throws LibraryError for an unknown
    /// channel or a value that is not finite or outside the channel's range; the library is then
    /// unchanged.
    void record(const AuKey& key, const std::map<std::string, float>& muscles,
                std::string name = {}, std::string note = {});
    /// Removes an entry; returns false when there was none.
    bool remove(const AuKey& key);

    /// The entry for a key, or nullptr.
    const AuEntry* find(const AuKey& key) const;
    const AuEntry* find(int au) const;
    bool contains(const AuKey& key) const { return find(key) != nullptr; }

    /// All entries in key order: 1, 1+2, 1+2+4, 1+4, 2, ... (each combination after its first
    /// part).
    std::vector<const AuEntry*> list() const;
    /// The combination keys, in key order.
    std::vector<AuKey> combinations() const;
    std::size_t size() const { return entries_.size(); }
    bool empty() const { return entries_.empty(); }

    const ChannelSet& channels() const { return channels_; }

    /// The file text: pretty-printed, keys in numeric order, muscles by name, values rounded to
    /// 4 decimals, so that a recalibration gives a small diff.
    std::string toJson() const;
    /// Writes toJson() atomically (see writeFileAtomically). Throws LibraryError naming the file
    /// and the reason; the previous file is then untouched.
    void save(const std::filesystem::path& path) const;

    friend bool operator==(const AuLibrary&, const AuLibrary&) = default;

  private:
    ChannelSet channels_;
    std::map<AuKey, AuEntry> entries_;
};

}  // namespace facsimile::facs
