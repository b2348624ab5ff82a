#include "facs/expressions.hpp"

#include <algorithm>

#include "facs/ascii.hpp"
#include "facs/json_support.hpp"

namespace facsimile::facs {

using detail::Json;

namespace {

std::string_view trim(std::string_view text) {
    while (!text.empty() && ascii::isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && ascii::isSpace(text.back())) text.remove_suffix(1);
    return text;
}

/// Why `name` cannot name an expression, or "".
std::string checkName(const std::string& name) {
    if (name.empty()) return "an expression needs a name";
    if (!ascii::isLetter(name.front())) return "a name starts with a letter";
    if (trim(name) != name) return "a name has no leading or trailing spaces";
    for (char c : name)
        if (!ascii::isLetter(c) && !ascii::isDigit(c) && c != '_' && c != '-' && c != ' ')
            return "a name holds only letters, digits, '_', '-' and spaces";
    try {
        parseExpression(name);
        return "the name reads as FACS notation";
    } catch (const NotationError&) {
        return {};
    }
}

}  // namespace

ExpressionSet ExpressionSet::load(const std::filesystem::path& path) {
    return parse(detail::readTextFile<ExpressionSetError>(path), path.string());
}

ExpressionSet ExpressionSet::parse(std::string_view json_text, const std::string& origin) {
    const Json root = detail::parseJson<ExpressionSetError>(json_text, origin);
    detail::checkHeader<ExpressionSetError>(root, origin, kFormat, kVersion);
    detail::checkFields<ExpressionSetError>(root, origin, "",
                                            {"format", "version", "note", "expressions"});
    const auto list = root.find("expressions");
    if (list == root.end()) throw ExpressionSetError(origin + ": expressions: missing");
    if (!list->is_object())
        throw ExpressionSetError(origin + ": " +
                                 detail::typeMessage("expressions", "an object", *list));
    ExpressionSet set;
    for (auto it = list->begin(); it != list->end(); ++it) {
        const std::string path = detail::keyPath("expressions", it.key());
        if (std::string why = checkName(it.key()); !why.empty())
            throw ExpressionSetError(origin + ": " + path + ": " + why);
        if (const NamedExpression* earlier = set.find(it.key()))
            throw ExpressionSetError(origin + ": " + path + ": the same name as " +
                                     detail::jsonQuoted(earlier->name) + " (names ignore case)");
        if (!it.value().is_string())
            throw ExpressionSetError(origin + ": " +
                                     detail::typeMessage(path, "notation text", it.value()));
        NamedExpression entry;
        entry.name = it.key();
        entry.text = it.value().get<std::string>();
        try {
            entry.expression = parseExpression(entry.text);
        } catch (const NotationError& error) {
            throw ExpressionSetError(origin + ": " + path + ": " + error.reason() + " (at " +
                                     std::to_string(error.position()) + " in " +
                                     detail::jsonQuoted(entry.text) + ")");
        }
        set.entries_.push_back(std::move(entry));
    }
    return set;
}

std::vector<std::string> ExpressionSet::names() const {
    std::vector<std::string> result;
    for (const NamedExpression& entry : entries_) result.push_back(entry.name);
    return result;
}

const NamedExpression* ExpressionSet::find(std::string_view name) const {
    const std::string wanted = ascii::lower(trim(name));
    for (const NamedExpression& entry : entries_)
        if (ascii::lower(entry.name) == wanted) return &entry;
    return nullptr;
}

std::optional<Expression> ExpressionSet::composeWithNames(std::string_view text) const {
    if (text.find('+') == std::string_view::npos ||
        text.find_first_of("{},") != std::string_view::npos)
        return std::nullopt;
    Expression composed;
    std::vector<std::string> origins;  // the token each unit came from, for messages
    bool any_name = false;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t plus = std::min(text.find('+', start), text.size());
        const std::string_view token = text.substr(start, plus - start);
        Expression part;
        if (const NamedExpression* named = find(token)) {
            any_name = true;
            part = named->expression;
        } else {
            try {
                part = parseExpression(token);
            } catch (const NotationError& e) {
                if (!any_name && plus == text.size()) return std::nullopt;
                throw NotationError(start + e.position(), e.reason());
            }
        }
        for (const AuActivation& unit : part.units) {
            for (std::size_t i = 0; i < composed.units.size(); ++i) {
                const AuActivation& earlier = composed.units[i];
                const bool sides_overlap = earlier.side == Side::Both || unit.side == Side::Both ||
                                           earlier.side == unit.side;
                if (earlier.au == unit.au && sides_overlap)
                    throw NotationError(start, "AU " + std::to_string(unit.au) +
                                                   " appears twice (in '" + origins[i] +
                                                   "' and in '" + std::string(trim(token)) + "')");
            }
            composed.units.push_back(unit);
            origins.emplace_back(trim(token));
        }
        start = plus + 1;
    }
    if (!any_name) return std::nullopt;
    return composed;
}

Expression ExpressionSet::resolve(std::string_view text) const {
    if (const NamedExpression* named = find(text)) return named->expression;
    if (std::optional<Expression> composed = composeWithNames(text)) return *composed;
    try {
        return parseExpression(text);
    } catch (const NotationError&) {
        // Two letters in a row never start notation, so the user meant a name.
        const std::size_t start = text.find_first_not_of(" \t\r\n");
        if (start != std::string_view::npos && start + 1 < text.size() &&
            ascii::isLetter(text[start]) && ascii::isLetter(text[start + 1])) {
            std::string known;
            for (const NamedExpression& entry : entries_)
                known += (known.empty() ? "" : ", ") + entry.name;
            throw NotationError(start, "unknown expression " + detail::jsonQuoted(trim(text)) +
                                           " (known: " + (known.empty() ? "none" : known) + ")");
        }
        throw;
    }
}

}  // namespace facsimile::facs
