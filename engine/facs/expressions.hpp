#pragma once
// Named expressions (data/expressions.json):
//
//   {"format": "facsimile.expressions", "version": 1,
//    "expressions": {"neutral": "", "happiness": "1+6+12+14", ...}}
//
// Each value is any text form of notation.hpp. Names start with a letter, hold letters, digits,
// '_', '-' or spaces, are unique ignoring case, and must not themselves read as notation.
// Immutable after loading.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facs/errors.hpp"
#include "facs/notation.hpp"

namespace facsimile::facs {

struct NamedExpression {
    std::string name;
    std::string text;  ///< as written in the file
    Expression expression;
};

class ExpressionSet {
  public:
    static constexpr std::string_view kFormat = "facsimile.expressions";
    static constexpr int kVersion = 1;

    /// Reads and validates an expressions file. Throws ExpressionSetError naming the file, the
    /// expression and, for notation errors, the position in its text.
    static ExpressionSet load(const std::filesystem::path& path);
    /// As load, from text; `origin` names the source in messages.
    static ExpressionSet parse(std::string_view json_text, const std::string& origin);

    /// In file order.
    const std::vector<NamedExpression>& entries() const { return entries_; }
    std::vector<std::string> names() const;
    /// The expression with this name, ignoring case and surrounding whitespace, or nullptr.
    const NamedExpression* find(std::string_view name) const;

    /// An expression name, any notation text, or names and AUs joined by '+' ("happiness+51C").
    /// Throws NotationError for text that is none of these;
    /// for a word that is not a known name the reason lists the known names.
    Expression resolve(std::string_view text) const;
    /// "happiness+51C+64B": expression names and AUs joined by '+', their units in the order
    /// written. nullopt when no part is a name (plain notation). Throws NotationError for a part
    /// that is neither, or an AU given twice (in a name and again after it).
    std::optional<Expression> composeWithNames(std::string_view text) const;

  private:
    std::vector<NamedExpression> entries_;
};

}  // namespace facsimile::facs
