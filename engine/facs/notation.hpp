#pragma once
// Expressions as text. One token grammar serves the GUI, the command line and the wire:
//
//   expression := [ '{' ] [ token { ('+' | ',') token } ] [ '}' ]     braces both or neither
//   token      := [ 'L' | 'R' ] code [ letter | ':' number ]
//   letter     := 'A'..'E'  (A=0.2 B=0.4 C=0.6 D=0.8 E=1.0)
//
// e.g. the paper's packet "{1,6,12,14}", FACS notation "1+2+5B+26", unilateral "L12" / "R12C",
// explicit intensity "12:0.75". No intensity means 1.0. Whitespace between tokens, separators
// and token parts is ignored; letters may be lower case. An empty text (or "{}") is the neutral
// face. Non-additive combinations are not written here: the blender derives them.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::facs {

/// Which side of the face an AU acts on; Left is the subject's own left.
enum class Side { Both, Left, Right };

std::string_view sideName(Side side);

/// One AU at an intensity in 0..1.
struct AuActivation {
    int au{0};
    float intensity{1.0f};
    Side side{Side::Both};

    friend bool operator==(const AuActivation&, const AuActivation&) = default;
};

/// A set of AUs, in the order written. Parsed expressions never repeat an AU on a side.
struct Expression {
    std::vector<AuActivation> units;

    bool empty() const { return units.empty(); }
    /// The activation of `au` on exactly `side`, or nullptr.
    const AuActivation* find(int au, Side side = Side::Both) const;

    friend bool operator==(const Expression&, const Expression&) = default;
};

/// A text that is not a valid expression. position() is the 0-based byte offset of the problem
/// in the text given to the parser; reason() is the message without the position.
class NotationError : public std::runtime_error {
  public:
    NotationError(std::size_t position, std::string reason);
    std::size_t position() const { return position_; }
    const std::string& reason() const { return reason_; }

  private:
    std::size_t position_;
    std::string reason_;
};

/// Parses any text form above. Throws NotationError, e.g. "AU 99 is not a FACS code",
/// "intensity 1.7 is outside 0..1", "unexpected '%'", "empty token", "AU 12 appears twice"
/// (L12 with R12 is fine; 12 with L12 is not, since 12 already covers both sides).
Expression parseExpression(std::string_view text);

/// The intensity letter (A..E) whose value equals `intensity` exactly, or '\0'.
char intensityLetter(float intensity);
/// Value of an intensity letter A..E (either case); throws std::invalid_argument otherwise.
float letterIntensity(char letter);

/// One token: "12" (intensity 1), "5B", "L12C", "12:0.75". Intensities that are not exactly a
/// letter are written with the shortest digits that read back as the same float.
std::string formatToken(const AuActivation& unit);
/// FACS notation, tokens joined by '+': "1+2+5B+26". The neutral face is "".
std::string formatFacs(const Expression& expression);
/// The paper's packet: "{1,6,12,14}", no spaces. The neutral face is "{}".
std::string formatPacket(const Expression& expression);

/// Shortest fixed-notation text that reads back as exactly `value` ("0.75", "2", "0.3").
std::string formatNumber(float value);

}  // namespace facsimile::facs
