#include "facs/au_key.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <stdexcept>

namespace facsimile::facs {

namespace {

// Numbers in 1..64 that FACS never assigned to an action.
constexpr std::array kUnassigned{3, 40, 47, 48, 49, 50, 59, 60};

std::string checkParts(const std::vector<int>& parts) {
    if (parts.empty()) return "an AU key needs at least one AU";
    for (std::size_t i = 0; i < parts.size(); ++i) {
        if (!isFacsCode(parts[i])) return "AU " + std::to_string(parts[i]) + " is not a FACS code";
        if (i > 0 && parts[i] == parts[i - 1])
            return "AU " + std::to_string(parts[i]) + " appears twice";
        if (i > 0 && parts[i] < parts[i - 1]) {
            std::vector<int> sorted = parts;
            std::sort(sorted.begin(), sorted.end());
            return "combination parts must be in ascending order (write \"" +
                   AuKey(sorted).toString() + "\")";
        }
    }
    return {};
}

}  // namespace

bool isHeadOrEyePosition(int au) {
    return (au >= 51 && au <= 58) || (au >= 61 && au <= 64);
}

bool isFacsCode(int au) {
    if (au < kFirstAuCode || au > kLastAuCode) return false;
    return std::find(kUnassigned.begin(), kUnassigned.end(), au) == kUnassigned.end();
}

const std::vector<int>& allFacsCodes() {
    static const std::vector<int> codes = [] {
        std::vector<int> result;
        for (int au = kFirstAuCode; au <= kLastAuCode; ++au)
            if (isFacsCode(au)) result.push_back(au);
        return result;
    }();
    return codes;
}

AuKey::AuKey(int au) : AuKey(std::vector<int>{au}) {}

AuKey::AuKey(std::vector<int> parts) : parts_(std::move(parts)) {
    if (std::string reason = checkParts(parts_); !reason.empty())
        throw std::invalid_argument(reason);
}

std::optional<AuKey> AuKey::parse(std::string_view text, std::string* reason) {
    auto fail = [&](std::string why) -> std::optional<AuKey> {
        if (reason) *reason = std::move(why);
        return std::nullopt;
    };
    if (text.empty()) return fail("empty AU key");
    std::vector<int> parts;
    std::size_t start = 0;
    while (true) {
        std::size_t end = text.find('+', start);
        std::string_view piece = text.substr(
            start, end == std::string_view::npos ? std::string_view::npos : end - start);
        if (piece.empty()) return fail("empty part in AU key \"" + std::string(text) + "\"");
        if (!std::all_of(piece.begin(), piece.end(), [](char c) { return c >= '0' && c <= '9'; }))
            return fail("\"" + std::string(text) +
                        "\" is not an AU number or a combination like 1+4");
        if (piece.size() > 1 && piece.front() == '0')
            return fail("AU \"" + std::string(piece) + "\" has a leading zero");
        int au = 0;
        auto [ptr, ec] = std::from_chars(piece.data(), piece.data() + piece.size(), au);
        if (ec != std::errc() || ptr != piece.data() + piece.size())
            return fail("AU " + std::string(piece) + " is not a FACS code");
        parts.push_back(au);
        if (end == std::string_view::npos) break;
        start = end + 1;
    }
    if (std::string why = checkParts(parts); !why.empty()) return fail(why);
    return AuKey(std::move(parts));
}

std::string AuKey::toString() const {
    std::string text;
    for (int part : parts_) {
        if (!text.empty()) text += '+';
        text += std::to_string(part);
    }
    return text;
}

}  // namespace facsimile::facs
