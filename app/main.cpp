// facsimile: FACS-driven facial animation. No arguments opens the tool suite; subcommands make
// every capability scriptable.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "commands.hpp"
#include "stream/protocol.hpp"
#include "ui/suite.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
    CLI::App app{
        "facsimile: a FACS-driven face on a Waters muscle rig, animated from AU streams.\n"
        "With no subcommand it opens the tool suite."};
    app.require_subcommand(0, 1);
    app.set_version_flag("--version", std::string("facsimile ") + facsimile::app::version() +
                                          " (commit " + facsimile::app::buildCommit() + ")");
    facsimile::ui::SuiteOptions suite;
    app.add_option(
           "--quit-after-frames", suite.quit_after_frames,
           "open the suite, draw this many frames, then exit (smoke tests, scripted screenshots)")
        ->check(CLI::PositiveNumber);
    app.add_option("--screenshot", suite.screenshot,
                   "with --quit-after-frames: save the whole window as PNG");
    app.add_option("--expression", suite.expression,
                   "open the suite composing this expression (a name or AUs)");
    app.add_flag("--stream", suite.stream,
                 "open the suite playing the local demo stream (START on the Network panel)");
    app.add_option("--stream-source", suite.stream_source,
                   "the demo server's source: a script or an OpenFace CSV (default: the six basic "
                   "expressions)")
        ->check(CLI::ExistingFile);
    app.add_option(
           "--stream-mode", suite.stream_mode,
           "the stream mode the player offers: full (the paper's), changes, keyframes or live")
        ->check(CLI::IsMember({"full", "changes", "keyframes", "live"}));
    app.add_option("--connect", suite.connect,
                   "open the suite playing the stream of a server: [HOST:]PORT, e.g. 9999 or "
                   "10.0.0.2:9999")
        ->check([](const std::string& text) {
            try {
                facsimile::stream::parseHostPort(text);
                return std::string();
            } catch (const std::exception& e) {
                return std::string(e.what());
            }
        });
    facsimile::app::addRenderCommand(app);
    facsimile::app::addRigCommand(app);
    facsimile::app::addServeCommand(app);
    facsimile::app::addPlayCommand(app);
    facsimile::app::addBlendCommand(app);
    facsimile::app::addMixCommand(app);
    facsimile::app::addEncodeCommand(app);
    facsimile::app::addBenchCommand(app);
    facsimile::app::addRelayCommand(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "facsimile: %s\n", e.what());
        return 1;
    }
    if (!app.get_subcommands().empty()) return 0;
    try {
        return facsimile::ui::runSuite(suite);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "facsimile: %s\n", e.what());
        return 1;
    }
}
