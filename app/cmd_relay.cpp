// `facsimile relay nats://HOST:PORT/SUBJECT --port P`: subscribes to a stream on NATS (published
// by `serve --publish`) and serves it to players with the paper's protocol, each with its own
// Receiver flow control, until interrupted (Ctrl-C or SIGTERM). The first line on standard output
// is "listening on HOST:PORT" once NATS is reached.

#include <signal.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "arguments.hpp"
#include "commands.hpp"
#include "stream/nats_relay.hpp"
#include "stream/server.hpp"

namespace facsimile::app {
namespace {

struct RelayArguments {
    RelayArguments() {
        settings.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    }
    std::string address;
    stream::ServerSettings settings;
    stream::NatsRelaySettings relay;
    std::string mode = "full";
    double step = 0.02;
};

void runRelay(RelayArguments& args) {
    stream::NatsAddress address;
    try {
        address = stream::parseNatsAddress(args.address);
    } catch (const std::invalid_argument& error) {
        throw CommandError(std::string("relay: ") + error.what());
    }
    args.settings.encoding.mode = parseStreamModeArgument(args.mode);
    args.settings.encoding.step_hundredths = parseStepHundredths(args.step);

    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    // Blocked before any thread exists (the library's, the server's), so only sigwait() sees them.
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    auto print = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    };
    try {
        std::shared_ptr<stream::NatsRelaySource> source;
        try {
            source = std::make_shared<stream::NatsRelaySource>(address, args.relay, print);
            source->start();
        } catch (const std::invalid_argument& error) {
            throw CommandError(std::string("relay: --publisher-timeout: ") + error.what());
        } catch (const stream::NatsError& error) {
            throw CommandError(std::string("relay: ") + error.what());
        }
        stream::Server server(source, args.settings, print);
        server.start();
        print("relaying " + source->origin() + " to players on " + server.address() + ", " +
              std::to_string(args.settings.threads) + " thread" +
              (args.settings.threads == 1 ? "" : "s"));
        int received = 0;
        sigwait(&signals, &received);
        print(std::string("interrupted (") + (received == SIGINT ? "SIGINT" : "SIGTERM") +
              "): stopping");
        server.stop();
    } catch (const stream::ServerError& error) {
        pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
        if (!error.problems().empty())
            throw CommandError("cannot relay: " + describeServerProblems(error.problems()));
        throw CommandError(error.what());
    } catch (const CommandError&) {
        pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
        throw;
    }
    pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
}

}  // namespace

void addRelayCommand(CLI::App& app) {
    auto args = std::make_shared<RelayArguments>();
    auto* command = app.add_subcommand(
        "relay",
        "Subscribe to an AU stream on NATS (serve --publish) and serve it to players over TCP, "
        "each with its own flow control; runs until Ctrl-C");
    command
        ->add_option("ADDRESS", args->address,
                     "nats://HOST:PORT[,HOST:PORT...]/SUBJECT: cluster members to try in order, "
                     "and the stream's subject (e.g. face.alice)")
        ->required();
    command->add_option("--host", args->settings.host, "address to listen on for players")
        ->capture_default_str();
    command->add_option("--port", args->settings.port, "TCP port for players; 0 takes a free one")
        ->capture_default_str();
    command
        ->add_option("--threads", args->settings.threads,
                     "I/O threads the players are spread over (default: one per core)")
        ->capture_default_str();
    command
        ->add_option("--window", args->settings.window,
                     "packets a player may have unacknowledged (1 = stop and wait)")
        ->capture_default_str();
    command
        ->add_option("--max-clients", args->settings.max_clients,
                     "players served at once; one more is told \"server full\" and closed")
        ->capture_default_str();
    command
        ->add_option("--ack-timeout", args->settings.ack_timeout_seconds,
                     "close a player that leaves a packet unacknowledged this many seconds while "
                     "not paused (0 never)")
        ->capture_default_str();
    command
        ->add_option("--publisher-timeout", args->relay.publisher_timeout_seconds,
                     "end the stream for every player (they get {-2}) when no message has come "
                     "for this many seconds")
        ->capture_default_str();
    command
        ->add_option("--mode", args->mode,
                     "to players that offer it: full (the paper's packets), changes or keyframes")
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
    command->callback([args] { runRelay(*args); });
}

}  // namespace facsimile::app
