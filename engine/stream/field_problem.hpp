#pragma once
// Validation as data: a problem with one field of a settings struct, named by an enum rather than
// by any front end's word for it. Each front end names the field in its own terms (the command
// line by its flag, the suite by its Figure 4 label) when it shows the message.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::stream {

template <class Field>
struct FieldProblem {
    Field field{};
    /// What is wrong, written to follow the field's name: "0 is outside 1..65535". Where it
    /// refers to a second field, that field is `related` and appears as "{related}".
    std::string message;
    std::optional<Field> related;

    /// "NAME MESSAGE", each field named by `name_of` (a callable Field -> string).
    template <class Namer>
    std::string describe(Namer&& name_of) const {
        std::string text = message;
        if (related) {
            constexpr std::string_view kToken = "{related}";
            if (const std::size_t at = text.find(kToken); at != std::string::npos)
                text.replace(at, kToken.size(), std::string(name_of(*related)));
        }
        return std::string(name_of(field)) + " " + text;
    }

    friend bool operator==(const FieldProblem&, const FieldProblem&) = default;
};

/// Every problem described with `name_of`, joined by `separator`.
template <class Field, class Namer>
std::string describeAll(const std::vector<FieldProblem<Field>>& problems, Namer&& name_of,
                        std::string_view separator = "; ") {
    std::string text;
    for (const FieldProblem<Field>& problem : problems)
        text += (text.empty() ? "" : std::string(separator)) + problem.describe(name_of);
    return text;
}

}  // namespace facsimile::stream
