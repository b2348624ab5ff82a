// `facsimile relay nats://HOST:PORT/SUBJECT --port P`: subscribes to a stream on NATS (published
// by `serve --publish`) and serves it to players with the paper's protocol, each with its own
// Receiver flow control, until interrupted (Ctrl-C or SIGTERM). The first line on standard output
// is "listening on HOST:PORT" once NATS is reached.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "serving.hpp"
#include "stream/nats_relay.hpp"
#include "stream/server.hpp"

namespace facsimile::app {
namespace {

struct RelayArguments {
    std::string address;
    ServerOptions server;
    stream::NatsRelaySettings relay;
};

void runRelay(RelayArguments& args) {
    stream::NatsAddress address;
    try {
        address = stream::parseNatsAddress(args.address);
    } catch (const std::invalid_argument& error) {
        throw CommandError(std::string("relay: ") + error.what());
    }
    applyServerOptions(args.server);
    const stream::ServerSettings& settings = args.server.settings;
    StopSignals signals;
    auto print = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    };
    std::shared_ptr<stream::NatsRelaySource> source;
    try {
        source = std::make_shared<stream::NatsRelaySource>(address, args.relay, print);
    } catch (const std::invalid_argument& error) {
        throw CommandError(std::string("relay: --publisher-timeout: ") + error.what());
    }
    try {
        // The settings are checked before NATS is reached, the port bound after.
        stream::Server server(source, settings, print);
        try {
            source->start();
        } catch (const stream::NatsError& error) {
            throw CommandError(std::string("relay: ") + error.what());
        }
        server.start();
        print("relaying " + source->origin() + " to players on " + server.address() + ", " +
              std::to_string(settings.threads) + " thread" + (settings.threads == 1 ? "" : "s"));
        print("interrupted (" + signals.wait() + "): stopping");
        server.stop();
    } catch (const stream::ServerError& error) {
        throwServerError(error, "relay");
    }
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
    addServerOptions(*command, args->server, "players");
    command
        ->add_option("--publisher-timeout", args->relay.publisher_timeout_seconds,
                     "end the stream for every player (they get {-2}) when no message has come "
                     "for this many seconds")
        ->capture_default_str();
    command->callback([args] { runRelay(*args); });
}

}  // namespace facsimile::app
