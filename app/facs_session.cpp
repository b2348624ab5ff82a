#include "facs_session.hpp"

#include "commands.hpp"

namespace facsimile::app {

FacsSession FacsSession::load(const std::string& library_path) {
    face::FaceModel face = face::FaceModel::loadDefault();
    facs::ShippedData data = facs::ShippedData::load();
    std::filesystem::path path = library_path.empty() ? facs::defaultLibraryPath() : std::filesystem::path(library_path);
    facs::AuLibrary library = facs::AuLibrary::load(path, facs::fromRig(face.rig));
    return FacsSession{std::move(face), std::move(data), std::move(library)};
}

std::string describeNotationError(const std::string& text, const facs::NotationError& error) {
    // main() prints "facsimile: " before the message; the caret lines up under the text.
    const std::string lead = "facsimile: in '";
    return "in '" + text + "': " + error.reason() + "\n" + std::string(lead.size() + error.position(), ' ') +
           "^ (character " + std::to_string(error.position() + 1) + ")";
}

facs::Expression resolveExpression(const facs::ExpressionSet& expressions, const std::string& text) {
    try {
        return expressions.resolve(text);
    } catch (const facs::NotationError& e) {
        throw CommandError(describeNotationError(text, e));
    }
}

facs::Expression FacsSession::resolve(const std::string& text) const {
    return resolveExpression(data.expressions, text);
}

facs::Evaluation FacsSession::evaluate(const facs::Expression& expression, bool use_rules,
                                       facs::MixerKind mixer) const {
    return facs::evaluate(expression, library, use_rules ? &data.rules : nullptr, mixer);
}

facs::MixerKind parseMixerOption(const std::string& text) {
    auto kind = facs::parseMixerKind(text);
    if (!kind) throw CommandError("--mixer '" + text + "': expected average or maximum");
    return *kind;
}

}  // namespace facsimile::app
