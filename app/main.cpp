// facsimile: FACS-driven facial animation. No arguments opens the tool suite; subcommands make
// every capability scriptable.

#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "commands.hpp"

int main(int argc, char** argv) {
    CLI::App app{"facsimile: a FACS-driven face on a Waters muscle rig, animated from AU streams"};
    app.require_subcommand(0, 1);
    facsimile::app::addRenderCommand(app);
    facsimile::app::addRigCommand(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "facsimile: %s\n", e.what());
        return 1;
    }
    if (app.get_subcommands().empty()) {
        std::fprintf(stderr, "facsimile: the tool suite is not built yet\n");
        return 1;
    }
    return 0;
}
