#pragma once
// What the FACS subcommands load: the face (for its channels), the shipped rules and
// expressions, and an AU library. Errors become CommandError naming the file.

#include <string>

#include "face/face_model.hpp"
#include "facs/evaluate.hpp"
#include "facs/shipped_data.hpp"

namespace facsimile::app {

struct FacsSession {
    face::FaceModel face;
    facs::ShippedData data;
    facs::AuLibrary library;

    /// `library_path` empty: the shipped data/au_library.json.
    static FacsSession load(const std::string& library_path);

    /// An expression name or any text form; a notation error shows the text with a caret.
    facs::Expression resolve(const std::string& text) const;
    facs::Evaluation evaluate(const facs::Expression& expression, bool use_rules, facs::MixerKind mixer) const;
};

facs::MixerKind parseMixerOption(const std::string& text);

/// "in 'TEXT': REASON" and a caret under the offending character.
std::string describeNotationError(const std::string& text, const facs::NotationError& error);
/// An expression name or notation; a notation error becomes a CommandError with a caret.
facs::Expression resolveExpression(const facs::ExpressionSet& expressions, const std::string& text);

}  // namespace facsimile::app
