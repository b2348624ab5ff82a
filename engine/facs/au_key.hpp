#pragma once
// FACS action-unit codes and the keys of an AU library: a single code ("12") or a non-additive
// combination of codes ("1+4"). The set of valid codes is part of FACS itself, so it is compiled
// in; names and muscles live in data/facs/au_catalogue.json (see catalogue.hpp).

#include <compare>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::facs {

/// Lowest and highest number facsimile accepts as an AU code.
inline constexpr int kFirstAuCode = 1;
inline constexpr int kLastAuCode = 64;

/// True for the FACS codes in 1..64. 3, 40, 47-50, 59 and 60 are numbers FACS never assigned.
bool isFacsCode(int au);

/// True for the head positions (51-58) and eye positions (61-64): the whole head or both eyes
/// move, so these codes have no left or right form.
bool isHeadOrEyePosition(int au);

/// All FACS codes in ascending order.
const std::vector<int>& allFacsCodes();

/// A library key: one AU code, or two or more distinct codes in ascending order (a non-additive
/// combination such as 1+4). Keys order numerically: 1 < 1+2 < 1+2+4 < 1+4 < 2 < ... so every
/// combination sorts right after its first part.
class AuKey {
  public:
    AuKey() = default;
    /// A single AU. Throws std::invalid_argument when `au` is not a FACS code.
    explicit AuKey(int au);
    /// A combination or single AU from its parts in ascending order. Throws std::invalid_argument
    /// naming the problem (empty, not a FACS code, repeated or unordered part).
    explicit AuKey(std::vector<int> parts);

    /// Parses "12" or "1+4" (no spaces, no leading zeros, parts ascending). On failure returns
    /// nullopt and, when `reason` is given, stores why (e.g. "AU 3 is not a FACS code").
    static std::optional<AuKey> parse(std::string_view text, std::string* reason = nullptr);

    const std::vector<int>& parts() const { return parts_; }
    bool isCombination() const { return parts_.size() > 1; }
    bool empty() const { return parts_.empty(); }
    /// The only part of a single-AU key; undefined for combinations.
    int au() const { return parts_.front(); }

    /// "12" or "1+4": the form used in files.
    std::string toString() const;

    friend bool operator==(const AuKey&, const AuKey&) = default;
    friend std::strong_ordering operator<=>(const AuKey& a, const AuKey& b) {
        return a.parts_ <=> b.parts_;
    }

  private:
    std::vector<int> parts_;
};

}  // namespace facsimile::facs
