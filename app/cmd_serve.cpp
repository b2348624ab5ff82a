// `facsimile serve`: streams a script or an OpenFace CSV to remote players over TCP until
// interrupted (Ctrl-C or SIGTERM). The first line on standard output is "listening on HOST:PORT".

#include <signal.h>

#include <CLI/CLI.hpp>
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
#include "stream/facsvatar_publisher.hpp"
#include "stream/ingest_source.hpp"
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
    std::string mode = "full";
    double step = 0.02;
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
            std::to_string(settings.max_clients) + " clients";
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
    if (args.rate_given) args.settings.rate_hz = args.rate_hz;
    args.settings.encoding.mode = parseStreamModeArgument(args.mode);
    args.settings.encoding.step_hundredths = parseStepHundredths(args.step);
    const std::optional<facs::ExpressionSet> names = loadExpressionNames(args.expressions);
    auto print = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    };
    // Block the signals before the server thread and a tracker's receiving thread exist so that
    // they inherit the mask and only sigwait() below sees them.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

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
        pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
        throw CommandError(error.what());
    }
    const std::string summary = opened.summary + "; " + pacing(*opened.source, args.settings);

    std::unique_ptr<stream::FacsvatarPublisher> facsvatar;
    if (!args.facsvatar_out.endpoint.empty()) {
        args.facsvatar_out.rate_hz = args.settings.rate_hz;
        args.facsvatar_out.loop = args.settings.loop;
        try {
            facsvatar = std::make_unique<stream::FacsvatarPublisher>(opened.source,
                                                                     args.facsvatar_out, print);
        } catch (const stream::SourceError& error) {
            pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
            throw CommandError(error.what());
        }
    }
    try {
        stream::Server server(opened.source, args.settings, print);
        server.start();
        if (facsvatar) {
            facsvatar->start();
            print("publishing to FACSvatar at " + args.facsvatar_out.endpoint + ", topic '" +
                  args.facsvatar_out.topic + "'");
        }
        print("serving " + summary);
        int received = 0;
        sigwait(&signals, &received);
        print(std::string("interrupted (") + (received == SIGINT ? "SIGINT" : "SIGTERM") +
              "): stopping");
        server.stop();
        if (facsvatar) facsvatar->stop();
        if (opened.receiver) opened.receiver->stop();
    } catch (const stream::ServerError& error) {
        pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
        if (!error.problems().empty())
            throw CommandError("cannot serve: " + describeServerProblems(error.problems()));
        throw CommandError(error.what());
    } catch (const stream::SourceError& error) {  // --facsvatar-out refused by ZeroMQ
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
                     "script (one expression a line: notation or a name; '#' comments), "
                     "OpenFace 2.x CSV (recognised by its header), or a tracker "
                     "(docs/ingest.md): livelink://[HOST:]PORT, facsvatar://[HOST:]PORT[/TOPIC], "
                     "FILE.jsonl or - (MediaPipe blendshapes)")
        ->required();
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
    command
        ->add_option("--max-clients", args->settings.max_clients,
                     "clients served at once; one more is told \"server full\" and closed")
        ->capture_default_str();
    command
        ->add_option("--ack-timeout", args->settings.ack_timeout_seconds,
                     "close a client that leaves a packet unacknowledged this many seconds while "
                     "not paused (0 never)")
        ->capture_default_str();
    command->add_option("--expressions", args->expressions,
                        "named expressions for scripts (default: the shipped expressions.json)");
    addOpenFaceOptions(*command, args->openface);
    command
        ->add_option("--mode", args->mode,
                     "full (the paper's packets), or the extension changes or keyframes for "
                     "players that offer it (docs/protocol.md); others still get full")
        ->capture_default_str();
    command
        ->add_option("--tolerance", args->settings.encoding.tolerance,
                     "keyframes: largest miss allowed between key frames, AU intensity 0..1")
        ->capture_default_str();
    command
        ->add_option("--step", args->step,
                     "changes, keyframes: quantisation step of intensities, whole hundredths")
        ->capture_default_str();
    command
        ->add_option("--max-interval", args->settings.encoding.max_interval,
                     "keyframes: seconds between key frames at most")
        ->capture_default_str();
    command->callback([args, rate] {
        args->rate_given = rate->count() > 0;
        runServe(*args);
    });
}

}  // namespace facsimile::app
