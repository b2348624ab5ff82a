// `facsimile serve`: streams a script or an OpenFace CSV to remote players over TCP until
// interrupted (Ctrl-C or SIGTERM). The first line on standard output is "listening on HOST:PORT".

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "arguments.hpp"
#include "commands.hpp"
#include "face/data_paths.hpp"
#include "face/rig.hpp"
#include "facs/channel_set.hpp"
#include "facs/expressions.hpp"
#include "facs/library.hpp"
#include "facs/notation.hpp"
#include "serving.hpp"
#include "stream/facsvatar_publisher.hpp"
#include "stream/ingest_source.hpp"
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
    std::string mapping;  ///< trackers: the ARKit mapping file (default: the shipped one)
    std::string library;  ///< trackers: the AU library whose AUs are kept (default: shipped)
    stream::FacsvatarOutSettings facsvatar_out;  ///< endpoint empty: not published
    std::string record;   ///< livelink://: also record the datagrams to this file
    bool follow = false;  ///< SOURCE is an OpenFace CSV still being written
    OpenFaceArguments openface;
};

std::string pacing(const stream::FrameSource& source, const stream::ServerSettings& settings) {
    std::string text;
    if (settings.rate_hz)
        text = "paced at " + std::to_string(*settings.rate_hz) + " packets/s";
    else if (source.timed() && source.frameCount())
        text = "paced by the CSV timestamps";
    else if (source.timed())
        text = "as frames arrive";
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
    if (encoding.mode == stream::StreamMode::Live)
        text += "; live (tolerance " + facs::formatNumber(static_cast<float>(encoding.tolerance)) +
                ", step " + facs::formatNumber(encoding.step_hundredths / 100.0f) +
                ", max interval " + facs::formatNumber(static_cast<float>(encoding.max_interval)) +
                " s) to players that offer it";
    return text;
}

void runServe(ServeArguments& args) {
    if (args.rate_given) args.server.settings.rate_hz = args.rate_hz;
    applyServerOptions(args.server);
    const std::optional<facs::ExpressionSet> names = loadExpressionNames(args.expressions);
    std::optional<stream::NatsAddress> publish_to;
    if (!args.publish.empty()) {
        try {
            publish_to = stream::parseNatsAddress(args.publish);
        } catch (const std::invalid_argument& error) {
            throw CommandError(std::string("--publish ") + error.what());
        }
    }
    auto print = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    };
    // Blocked before the server thread and a tracker's receiving thread exist, so that they
    // inherit the mask and only the wait below sees them.
    StopSignals signals;

    stream::IngestOptions ingest;
    ingest.names = names ? &*names : nullptr;
    ingest.mapping = args.mapping;
    ingest.openface = args.openface.options();
    ingest.record = args.record;
    ingest.follow = args.follow;
    ingest.calibrated = [&args] {
        return std::optional<std::set<int>>(calibratedAus(args.library));
    };
    stream::OpenedSource opened;
    try {
        opened = stream::openSource(args.source, ingest, print);
    } catch (const std::runtime_error& error) {  // SourceError, MappingError, CommandError
        throw CommandError(error.what());
    }
    const std::string summary =
        opened.summary + "; " + pacing(*opened.source, args.server.settings);

    std::unique_ptr<stream::FacsvatarPublisher> facsvatar;
    if (!args.facsvatar_out.endpoint.empty()) {
        args.facsvatar_out.rate_hz = args.server.settings.rate_hz;
        args.facsvatar_out.loop = args.server.settings.loop;
        try {
            facsvatar = std::make_unique<stream::FacsvatarPublisher>(opened.source,
                                                                     args.facsvatar_out, print);
        } catch (const stream::SourceError& error) {
            throw CommandError(error.what());
        }
    }
    try {
        // The settings are checked before NATS is reached, the port bound after. The server and
        // the publishers read the same source, each through its own cursors.
        stream::Server server(opened.source, args.server.settings, print);
        std::unique_ptr<stream::NatsPublisher> publisher;
        if (publish_to) {
            stream::NatsPublisherSettings publishing;
            publishing.encoding = args.server.settings.encoding;
            publishing.rate_hz = args.server.settings.rate_hz;
            publishing.loop = args.server.settings.loop;
            publishing.key_interval_seconds = args.key_interval;
            try {
                publisher = std::make_unique<stream::NatsPublisher>(opened.source, *publish_to,
                                                                    publishing, print);
                publisher->start();
            } catch (const std::invalid_argument& error) {
                throw CommandError(std::string("--publish: ") + error.what());
            } catch (const stream::NatsError& error) {
                throw CommandError(std::string("--publish: ") + error.what());
            }
        }
        server.start();
        if (facsvatar) {
            facsvatar->start();
            print("publishing to FACSvatar at " + args.facsvatar_out.endpoint + ", topic '" +
                  args.facsvatar_out.topic + "'");
        }
        print("serving " + summary);
        print("interrupted (" + signals.wait() + "): stopping");
        server.stop();
        if (facsvatar) facsvatar->stop();
        if (opened.receiver) opened.receiver->stop();
    } catch (const stream::ServerError& error) {
        throwServerError(error, "serve");
    } catch (const stream::SourceError& error) {  // --facsvatar-out refused by ZeroMQ
        throw CommandError(error.what());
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
                     "script (one expression a line: notation or a name; '#' comments), "
                     "OpenFace 2.x CSV (recognised by its header), or a tracker "
                     "(docs/ingest.md): livelink://[HOST:]PORT, facsvatar://[HOST:]PORT[/TOPIC], "
                     "FILE.jsonl or - (MediaPipe blendshapes)")
        ->required();
    addServerOptions(*command, args->server, "clients");
    command->add_option("--mapping", args->mapping,
                        "trackers: the ARKit-to-FACS mapping (default: the shipped "
                        "mappings/arkit_to_facs.json)");
    command->add_flag("--follow", args->follow,
                      "SOURCE is an OpenFace CSV that FeatureExtraction is still writing: serve "
                      "its rows as they come, until OpenFace rewrites it at the end of its run");
    command->add_option("--record", args->record,
                        "livelink:// only: also record every datagram as it arrives, to serve "
                        "or encode later as a file");
    command->add_option("--facsvatar-out", args->facsvatar_out.endpoint,
                        "also publish the stream in FACSvatar's format to this ZeroMQ endpoint "
                        "(connecting, as its input modules do: tcp://127.0.0.1:5570)");
    command
        ->add_option("--facsvatar-topic", args->facsvatar_out.topic,
                     "--facsvatar-out: the topic of each message")
        ->capture_default_str();
    command->add_option("--library", args->library,
                        "trackers: keep only the AUs this AU library calibrates (default: the "
                        "shipped au_library.json)");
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
