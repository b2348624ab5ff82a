// `facsimile serve`: streams a script or an OpenFace CSV to remote players over TCP until
// interrupted (Ctrl-C or SIGTERM). The first line on standard output is "listening on HOST:PORT".

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "arguments.hpp"
#include "commands.hpp"
#include "face/data_paths.hpp"
#include "facs/expressions.hpp"
#include "facs/notation.hpp"
#include "serving.hpp"
#include "stream/nats_publisher.hpp"
#include "stream/server.hpp"
#include "stream/source.hpp"

namespace facsimile::app {
namespace {

struct ServeArguments {
    std::string source;
    std::string expressions;
    ServerOptions server;
    double rate_hz = 0.0;
    bool rate_given = false;
    std::string publish;  ///< nats://HOST:PORT/SUBJECT, or empty
    double key_interval = 1.0;
    OpenFaceArguments openface;
};

std::string pacing(const stream::StreamSource& source, const stream::ServerSettings& settings) {
    std::string text;
    if (settings.rate_hz)
        text = "paced at " + std::to_string(*settings.rate_hz) + " packets/s";
    else if (source.timed)
        text = "paced by the CSV timestamps";
    else
        text = "as fast as flow control allows";
    text += ", window " + std::to_string(settings.window) + ", at most " +
            std::to_string(settings.max_clients) + " clients on " +
            std::to_string(settings.threads) + " thread" + (settings.threads == 1 ? "" : "s");
    if (settings.loop) text += ", looping";
    const stream::EncoderSettings& encoding = settings.encoding;
    if (encoding.mode == stream::StreamMode::Changes)
        text += "; changes (step " + facs::formatNumber(encoding.step_hundredths / 100.0f) +
                ") to players that offer it";
    if (encoding.mode == stream::StreamMode::Keyframes)
        text += "; keyframes (tolerance " +
                facs::formatNumber(static_cast<float>(encoding.tolerance)) + ", step " +
                facs::formatNumber(encoding.step_hundredths / 100.0f) + ", max interval " +
                facs::formatNumber(static_cast<float>(encoding.max_interval)) +
                " s) to players that offer it";
    return text;
}

void runServe(ServeArguments& args) {
    if (args.rate_given) args.server.settings.rate_hz = args.rate_hz;
    applyServerOptions(args.server);
    const std::optional<facs::ExpressionSet> names = loadExpressionNames(args.expressions);
    stream::StreamSource source;
    try {
        source =
            stream::loadSource(args.source, names ? &*names : nullptr, args.openface.options());
    } catch (const stream::SourceError& error) {
        throw CommandError(error.what());
    }
    const std::string summary = source.describe() + "; " + pacing(source, args.server.settings);
    std::optional<stream::NatsAddress> publish_to;
    if (!args.publish.empty()) {
        try {
            publish_to = stream::parseNatsAddress(args.publish);
        } catch (const std::invalid_argument& error) {
            throw CommandError(std::string("--publish ") + error.what());
        }
    }
    // The server and the publisher read the same recording, each through its own cursors.
    auto shared = std::make_shared<stream::RecordedSource>(std::move(source));

    StopSignals signals;

    auto print = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    };
    try {
        // The settings are checked before NATS is reached, the port bound after.
        stream::Server server(shared, args.server.settings, print);
        std::unique_ptr<stream::NatsPublisher> publisher;
        if (publish_to) {
            stream::NatsPublisherSettings publishing;
            publishing.encoding = args.server.settings.encoding;
            publishing.rate_hz = args.server.settings.rate_hz;
            publishing.loop = args.server.settings.loop;
            publishing.key_interval_seconds = args.key_interval;
            try {
                publisher =
                    std::make_unique<stream::NatsPublisher>(shared, *publish_to, publishing, print);
                publisher->start();
            } catch (const std::invalid_argument& error) {
                throw CommandError(std::string("--publish: ") + error.what());
            } catch (const stream::NatsError& error) {
                throw CommandError(std::string("--publish: ") + error.what());
            }
        }
        server.start();
        print("serving " + summary);
        print("interrupted (" + signals.wait() + "): stopping");
        server.stop();
    } catch (const stream::ServerError& error) {
        throwServerError(error, "serve");
    }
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
    addServerOptions(*command, args->server, "clients");
    command->add_flag("--loop", args->server.settings.loop,
                      "start the source again at its end instead of ending the transmission");
    auto* rate =
        command->add_option("--rate", args->rate_hz,
                            "packets per second (default: CSV timestamps; scripts as fast as flow "
                            "control allows)");
    command->add_option("--publish", args->publish,
                        "also publish the stream, in --mode, to NATS: "
                        "nats://HOST:PORT[,HOST:PORT...]/SUBJECT (docs/scaling.md)");
    command
        ->add_option("--key-interval", args->key_interval,
                     "--publish with changes or keyframes: seconds between whole-face keys, the "
                     "longest a late joiner waits (full: every frame is one)")
        ->capture_default_str();
    command->add_option("--expressions", args->expressions,
                        "named expressions for scripts (default: the shipped expressions.json)");
    addOpenFaceOptions(*command, args->openface);
    command->callback([args, rate] {
        args->rate_given = rate->count() > 0;
        runServe(*args);
    });
}

}  // namespace facsimile::app
