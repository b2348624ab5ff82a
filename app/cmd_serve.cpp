// `facsimile serve`: streams a script or an OpenFace CSV to remote players over TCP until
// interrupted (Ctrl-C or SIGTERM). The first line on standard output is "listening on HOST:PORT".

#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "face/data_paths.hpp"
#include "facs/expressions.hpp"
#include "stream/server.hpp"
#include "stream/source.hpp"

namespace facsimile::app {
namespace {

struct ServeArguments {
    std::string source;
    std::string expressions;
    stream::ServerSettings settings;
    double rate_hz = 0.0;
    bool rate_given = false;
};

/// The named expressions scripts may use: --expressions FILE, else the shipped file if present.
std::optional<facs::ExpressionSet> loadNames(const std::string& explicit_path) {
    const std::filesystem::path path = explicit_path.empty()
                                           ? face::dataDirectory() / "expressions.json"
                                           : std::filesystem::path(explicit_path);
    if (explicit_path.empty() && !std::filesystem::exists(path)) return std::nullopt;
    try {
        return facs::ExpressionSet::load(path);
    } catch (const facs::FacsDataError& error) {
        throw CommandError(error.what());
    }
}

std::string pacing(const stream::StreamSource& source, const stream::ServerSettings& settings) {
    std::string text;
    if (settings.rate_hz)
        text = "paced at " + std::to_string(*settings.rate_hz) + " packets/s";
    else if (source.timed)
        text = "paced by the CSV timestamps";
    else
        text = "as fast as flow control allows";
    text += ", window " + std::to_string(settings.window);
    if (settings.loop) text += ", looping";
    return text;
}

void runServe(ServeArguments& args) {
    if (args.rate_given) args.settings.rate_hz = args.rate_hz;
    const std::optional<facs::ExpressionSet> names = loadNames(args.expressions);
    stream::StreamSource source;
    try {
        source = stream::loadSource(args.source, names ? &*names : nullptr);
    } catch (const stream::SourceError& error) {
        throw CommandError(error.what());
    }
    const std::string summary = source.describe() + "; " + pacing(source, args.settings);

    // Block the signals before the server thread exists so that it inherits the mask and only
    // sigwait() below sees them.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    auto print = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    };
    try {
        stream::Server server(std::move(source), args.settings, print);
        server.start();
        print("serving " + summary);
        int received = 0;
        sigwait(&signals, &received);
        print(std::string("interrupted (") + (received == SIGINT ? "SIGINT" : "SIGTERM") +
              "): stopping");
        server.stop();
    } catch (const stream::ServerError& error) {
        pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
        throw CommandError(error.what());
    }
    pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
}

}  // namespace

void addServeCommand(CLI::App& app) {
    auto args = std::make_shared<ServeArguments>();
    auto* command = app.add_subcommand(
        "serve",
        "Stream AU packets to remote players over TCP (a script of expressions, or an OpenFace "
        "CSV); runs until Ctrl-C");
    command
        ->add_option("SOURCE", args->source,
                     "script (one expression a line: notation or a name; '#' comments) or "
                     "OpenFace 2.x CSV (recognised by its header)")
        ->required();
    command->add_option("--host", args->settings.host, "address to listen on")
        ->capture_default_str();
    command->add_option("--port", args->settings.port, "TCP port; 0 takes a free one")
        ->capture_default_str();
    command->add_flag("--loop", args->settings.loop,
                      "start the source again at its end instead of ending the transmission");
    auto* rate =
        command->add_option("--rate", args->rate_hz,
                            "packets per second (default: CSV timestamps; scripts as fast as flow "
                            "control allows)");
    command
        ->add_option("--window", args->settings.window,
                     "packets a client may have unacknowledged (1 = stop and wait)")
        ->capture_default_str();
    command->add_option("--expressions", args->expressions,
                        "named expressions for scripts (default: the shipped expressions.json)");
    command->callback([args, rate] {
        args->rate_given = rate->count() > 0;
        runServe(*args);
    });
}

}  // namespace facsimile::app
