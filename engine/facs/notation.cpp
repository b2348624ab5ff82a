#include "facs/notation.hpp"

#include <array>
#include <charconv>
#include <optional>

#include "facs/ascii.hpp"
#include "facs/au_key.hpp"

namespace facsimile::facs {

namespace {

constexpr std::array<float, 5> kLetterValues{0.2f, 0.4f, 0.6f, 0.8f, 1.0f};

std::string describe(char c) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) {
        static constexpr char kHex[] = "0123456789abcdef";
        const auto byte = static_cast<unsigned char>(c);
        return std::string("byte 0x") + kHex[byte >> 4] + kHex[byte & 0xf];
    }
    return std::string("'") + c + "'";
}

/// Covered sides, for the duplicate check: Both covers Left and Right.
bool overlaps(Side a, Side b) {
    return a == Side::Both || b == Side::Both || a == b;
}

class Parser {
  public:
    explicit Parser(std::string_view text) : text_(text) {}

    Expression parse() {
        Expression expression;
        skipSpace();
        const bool braced = !atEnd() && peek() == '{';
        const std::size_t open_position = pos_;
        if (braced) {
            ++pos_;
            skipSpace();
        }
        const auto at_end = [&] { return atEnd() || (braced && peek() == '}'); };
        if (!at_end()) {
            while (true) {
                const std::size_t token_start = pos_;
                AuActivation unit = token();
                checkDuplicate(expression, unit, token_start);
                expression.units.push_back(unit);
                skipSpace();
                if (at_end()) break;
                if (peek() == '+' || peek() == ',') {
                    ++pos_;
                    skipSpace();
                    if (at_end() || peek() == '+' || peek() == ',') fail(pos_, "empty token");
                    continue;
                }
                if (peek() == '}') fail(pos_, "unexpected '}' without an opening '{'");
                fail(pos_, "expected '+' or ',' before " + describe(peek()));
            }
        }
        if (braced) {
            if (atEnd())
                fail(pos_, "missing '}' to close the '{' at " + std::to_string(open_position));
            ++pos_;
            skipSpace();
        }
        if (!atEnd()) fail(pos_, "unexpected " + describe(peek()) + " after the expression");
        return expression;
    }

  private:
    AuActivation token() {
        AuActivation unit;
        if (atEnd() || peek() == '+' || peek() == ',') fail(pos_, "empty token");
        const std::size_t side_position = pos_;
        const char first = ascii::upper(peek());
        if (first == 'L' || first == 'R') {
            unit.side = first == 'L' ? Side::Left : Side::Right;
            ++pos_;
            skipSpace();
        }
        const std::size_t code_start = pos_;
        if (atEnd() || !ascii::isDigit(peek())) {
            if (unit.side != Side::Both) fail(pos_, "expected an AU number after the side");
            if (atEnd() || peek() == '+' || peek() == ',') fail(pos_, "empty token");
            fail(pos_, "unexpected " + describe(peek()));
        }
        while (!atEnd() && ascii::isDigit(peek())) ++pos_;
        const std::string_view code = text_.substr(code_start, pos_ - code_start);
        int au = 0;
        auto [ptr, ec] = std::from_chars(code.data(), code.data() + code.size(), au);
        if (ec != std::errc() || ptr != code.data() + code.size() || !isFacsCode(au))
            fail(code_start, "AU " + std::string(code) + " is not a FACS code");
        unit.au = au;
        if (unit.side != Side::Both && isHeadOrEyePosition(au)) {
            fail(side_position,
                 "AU " + std::string(code) +
                     (au < 61 ? " is a head position: the whole head moves, so it has no left or "
                                "right form (for a sideways tilt write 55 or 56)"
                              : " is an eye position: both eyes move together, so it has no left "
                                "or right form"));
        }
        const std::size_t code_end = pos_;
        skipSpace();
        if (atEnd()) return unit;
        const char next = ascii::upper(peek());
        if (next >= 'A' && next <= 'E') {
            unit.intensity = letterIntensity(next);
            ++pos_;
            skipSpace();
            if (!atEnd() && peek() == ':')
                fail(pos_, "AU " + std::string(code) + " has both an intensity letter and a value");
        } else if (next == ':') {
            ++pos_;
            skipSpace();
            unit.intensity = number();
        } else if ((next == 'L' || next == 'R') && pos_ == code_end) {
            fail(pos_, std::string("unexpected ") + describe(peek()) +
                           " (write the side first: " + next + std::string(code) + ")");
        } else if (next >= 'F' && next <= 'Z' && pos_ == code_end) {
            fail(pos_, "unexpected " + describe(peek()) + " (intensity letters are A to E)");
        }
        return unit;
    }

    float number() {
        const std::size_t start = pos_;
        while (!atEnd() && ascii::isDigit(peek())) ++pos_;
        if (!atEnd() && peek() == '.') {
            ++pos_;
            while (!atEnd() && ascii::isDigit(peek())) ++pos_;
        }
        const std::string_view digits = text_.substr(start, pos_ - start);
        if (digits.empty() || digits == ".") {
            if (atEnd()) fail(start, "expected an intensity after ':'");
            fail(start, "expected an intensity after ':', not " + describe(text_[start]));
        }
        float value = 0;
        auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value,
                                         std::chars_format::fixed);
        if (ec != std::errc() || ptr != digits.data() + digits.size() || !(value >= 0.0f) ||
            !(value <= 1.0f))
            fail(start, "intensity " + std::string(digits) + " is outside 0..1");
        return value;
    }

    void checkDuplicate(const Expression& expression, const AuActivation& unit,
                        std::size_t position) const {
        for (const AuActivation& earlier : expression.units) {
            if (earlier.au != unit.au || !overlaps(earlier.side, unit.side)) continue;
            if (earlier.side == unit.side && unit.side != Side::Both)
                fail(position, std::string(unit.side == Side::Left ? "L" : "R") +
                                   std::to_string(unit.au) + " appears twice");
            fail(position, "AU " + std::to_string(unit.au) + " appears twice");
        }
    }

    [[noreturn]] void fail(std::size_t position, std::string reason) const {
        throw NotationError(position, std::move(reason));
    }

    bool atEnd() const { return pos_ >= text_.size(); }
    char peek() const { return text_[pos_]; }
    void skipSpace() {
        while (!atEnd() && ascii::isSpace(peek())) ++pos_;
    }

    std::string_view text_;
    std::size_t pos_ = 0;
};

}  // namespace

std::string_view sideName(Side side) {
    switch (side) {
        case Side::Both:
            return "both";
        case Side::Left:
            return "left";
        case Side::Right:
            return "right";
    }
    return "both";
}

const AuActivation* Expression::find(int au, Side side) const {
    for (const AuActivation& unit : units)
        if (unit.au == au && unit.side == side) return &unit;
    return nullptr;
}

NotationError::NotationError(std::size_t position, std::string reason)
    : std::runtime_error("at " + std::to_string(position) + ": " + reason),
      position_(position),
      reason_(std::move(reason)) {}

Expression parseExpression(std::string_view text) {
    return Parser(text).parse();
}

char intensityLetter(float intensity) {
    for (std::size_t i = 0; i < kLetterValues.size(); ++i)
        if (intensity == kLetterValues[i]) return static_cast<char>('A' + i);
    return '\0';
}

float letterIntensity(char letter) {
    const char c = ascii::upper(letter);
    if (c < 'A' || c > 'E')
        throw std::invalid_argument(std::string("intensity letter ") + describe(letter) +
                                    " is not one of A to E");
    return kLetterValues[static_cast<std::size_t>(c - 'A')];
}

std::string formatNumber(float value) {
    std::array<char, 64> buffer{};
    auto [ptr, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                   std::chars_format::fixed);
    if (ec != std::errc()) return std::to_string(value);
    return std::string(buffer.data(), ptr);
}

std::string formatToken(const AuActivation& unit) {
    std::string token;
    if (unit.side == Side::Left) token += 'L';
    if (unit.side == Side::Right) token += 'R';
    token += std::to_string(unit.au);
    if (unit.intensity == 1.0f) return token;
    if (const char letter = intensityLetter(unit.intensity); letter != '\0') {
        token += letter;
    } else {
        token += ':';
        token += formatNumber(unit.intensity);
    }
    return token;
}

namespace {

std::string join(const Expression& expression, char separator) {
    std::string text;
    for (const AuActivation& unit : expression.units) {
        if (!text.empty()) text += separator;
        text += formatToken(unit);
    }
    return text;
}

}  // namespace

std::string formatFacs(const Expression& expression) {
    return join(expression, '+');
}

std::string formatPacket(const Expression& expression) {
    // Appended, not "{" + join(...): GCC 12 at -O3 reports a false -Wstringop-overflow on a
    // character string put in front of a temporary std::string.
    std::string packet = "{";
    packet += join(expression, ',');
    packet += '}';
    return packet;
}

}  // namespace facsimile::facs
