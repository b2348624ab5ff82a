#pragma once
// A NATS cluster of its own for a test: `nodes` nats-server processes on loopback, each with a
// client port and a route port probed free at run time (below the ephemeral range), routes to every
// other node, started and stopped (or killed) by the test. Ready means a message published on the
// first node reaches a subscriber on each other node: the routes are up, not just the processes.
//
// Where nats-server is not installed or cannot run at all, natsServerProgram() says why and the
// test skips itself (facsimile::test::skip); every other failure fails the test.

#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <asio.hpp>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "stream/nats_connection.hpp"

namespace nats_fixture {

using namespace std::chrono_literals;

/// The nats-server executable on PATH (or in the sbin folders Debian puts it in), or nullopt
/// with the reason in `why`.
inline std::optional<std::string> natsServerProgram(std::string& why) {
    std::vector<std::string> folders;
    if (const char* path = std::getenv("PATH")) {
        std::string text = path;
        for (std::size_t start = 0; start <= text.size();) {
            const std::size_t colon = std::min(text.find(':', start), text.size());
            folders.push_back(text.substr(start, colon - start));
            start = colon + 1;
        }
    }
    for (const char* extra : {"/usr/sbin", "/usr/local/sbin", "/usr/local/bin", "/usr/bin"})
        folders.emplace_back(extra);
    for (const std::string& folder : folders) {
        const std::filesystem::path candidate = std::filesystem::path(folder) / "nats-server";
        if (!folder.empty() && ::access(candidate.c_str(), X_OK) == 0) {
            // It must run here at all: --version exits at once.
            const std::string probe = "'" + candidate.string() + "' --version >/dev/null 2>&1";
            if (std::system(probe.c_str()) != 0) {
                why = candidate.string() + " is installed but cannot run here";
                return std::nullopt;
            }
            return candidate.string();
        }
    }
    why = "nats-server is not installed (third_party/install_deps.sh installs it)";
    return std::nullopt;
}

/// The first port of the kernel's ephemeral range (what bind(0) and connect() hand out).
inline int firstEphemeralPort() {
    std::ifstream range("/proc/sys/net/ipv4/ip_local_port_range");
    int low = 32768;
    range >> low;
    return low;
}

/// `count` different loopback TCP ports, free now (all bound at once, then released), drawn at
/// random from the 12,000 ports below the ephemeral range. Never from inside it: a test running
/// beside this one (ctest -j, the TSan shards) binds servers to port 0 and connects clients, and
/// the kernel could hand it a port released here before nats-server has bound it; nats-server
/// would then fail to start while its port answers as some other server.
inline std::vector<int> freePorts(std::size_t count) {
    const int high = firstEphemeralPort();
    const int low = std::max(1024, high - 12000);
    std::mt19937 random(std::random_device{}());
    std::uniform_int_distribution<int> pick(low, high - 1);
    asio::io_context io;
    std::vector<std::unique_ptr<asio::ip::tcp::acceptor>> held;
    std::vector<int> ports;
    for (int tries = 0; ports.size() < count; ++tries) {
        REQUIRE_MESSAGE(tries < 1000, "no free loopback ports in " << low << ".." << high - 1);
        const int port = pick(random);
        if (std::find(ports.begin(), ports.end(), port) != ports.end()) continue;
        auto acceptor = std::make_unique<asio::ip::tcp::acceptor>(io);
        asio::error_code ec;
        acceptor->open(asio::ip::tcp::v4(), ec);
        if (!ec)
            acceptor->bind({asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)},
                           ec);
        if (ec) continue;  // taken
        held.push_back(std::move(acceptor));
        ports.push_back(port);
    }
    return ports;
}

/// True when something accepts TCP connections on the loopback port.
inline bool listening(int port) {
    asio::io_context io;
    asio::ip::tcp::socket socket(io);
    asio::error_code ec;
    socket.connect({asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)}, ec);
    return !ec;
}

class Cluster {
  public:
    struct Node {
        int client_port{0};
        int route_port{0};
        pid_t pid{-1};
    };

    /// Starts `nodes` nodes and waits (bounded) until the cluster routes messages. A node that
    /// exits while starting (its port taken between the probe and its bind) starts the cluster
    /// again on other ports, at most three times.
    Cluster(const std::string& program, int nodes) : program_(program) {
        for (int attempt = 1;; ++attempt) {
            if (startNodes(nodes)) break;
            stopAll();
            REQUIRE_MESSAGE(attempt < 3, "nats-server nodes exited while starting, "
                                             << attempt << " times on different ports");
        }
        REQUIRE_MESSAGE(waitRouted(), "the nats-server cluster did not route messages in time");
    }

    ~Cluster() { stopAll(); }
    Cluster(const Cluster&) = delete;
    Cluster& operator=(const Cluster&) = delete;

    int clientPort(int node) const { return nodes_[static_cast<std::size_t>(node)].client_port; }
    /// "127.0.0.1:PORT" of a node.
    std::string server(int node) const { return "127.0.0.1:" + std::to_string(clientPort(node)); }

    /// Ends a node: SIGKILL for a crash, SIGTERM for a shutdown; waits for the process.
    void stop(int node, int signal_number) {
        Node& n = nodes_[static_cast<std::size_t>(node)];
        if (n.pid <= 0) return;
        ::kill(n.pid, signal_number);
        int status = 0;
        ::waitpid(n.pid, &status, 0);
        n.pid = -1;
    }

  private:
    void stopAll() {
        for (std::size_t i = 0; i < nodes_.size(); ++i) stop(static_cast<int>(i), SIGTERM);
    }

    /// Launches every node on fresh ports; false when one exited instead of listening. A
    /// listening port alone is not enough: a node that failed to bind exits, and its port may
    /// be answered by whoever took it.
    bool startNodes(int count) {
        nodes_.clear();
        const std::vector<int> ports = freePorts(2 * static_cast<std::size_t>(count));
        for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i)
            nodes_.push_back({ports[2 * i], ports[2 * i + 1], -1});
        for (int i = 0; i < count; ++i) launch(i);
        for (int i = 0; i < count; ++i) {
            if (waitListening(i)) continue;
            REQUIRE_MESSAGE(exited(i), "nats-server node " << i + 1 << " did not start in 20 s");
            return false;
        }
        for (int i = 0; i < count; ++i)
            if (exited(i)) return false;
        return true;
    }

    /// True when the node's process has ended (reaped here, so stop() leaves it alone).
    bool exited(int index) {
        Node& node = nodes_[static_cast<std::size_t>(index)];
        if (node.pid <= 0) return true;
        int status = 0;
        if (::waitpid(node.pid, &status, WNOHANG) == 0) return false;
        node.pid = -1;
        return true;
    }

    void launch(int index) {
        Node& node = nodes_[static_cast<std::size_t>(index)];
        std::string routes;
        for (std::size_t j = 0; j < nodes_.size(); ++j)
            if (static_cast<int>(j) != index)
                routes += (routes.empty() ? "" : ",") + std::string("nats://127.0.0.1:") +
                          std::to_string(nodes_[j].route_port);
        std::vector<std::string> args{program_,
                                      "-a",
                                      "127.0.0.1",
                                      "-p",
                                      std::to_string(node.client_port),
                                      "-n",
                                      "facsimile-test-" + std::to_string(index + 1)};
        if (nodes_.size() > 1)
            for (const std::string& arg :
                 {std::string("--cluster_name"), std::string("facsimile-test"),
                  std::string("--cluster"), "nats://127.0.0.1:" + std::to_string(node.route_port),
                  std::string("--routes"), routes})
                args.push_back(arg);
        const pid_t pid = ::fork();
        REQUIRE_MESSAGE(pid >= 0, "cannot fork for nats-server");
        if (pid == 0) {
            // A test process that dies (a sanitizer's halt, a crash) takes its servers with it.
            ::prctl(PR_SET_PDEATHSIG, SIGKILL);
            // Quiet: its log would drown the test output.
            const int null = ::open("/dev/null", O_WRONLY);
            if (null >= 0) {
                ::dup2(null, STDOUT_FILENO);
                ::dup2(null, STDERR_FILENO);
            }
            std::vector<char*> argv;
            for (std::string& arg : args) argv.push_back(arg.data());
            argv.push_back(nullptr);
            ::execv(program_.c_str(), argv.data());
            ::_exit(127);
        }
        node.pid = pid;
    }

    bool waitListening(int index) {
        const auto deadline = std::chrono::steady_clock::now() + 20s;
        while (!listening(clientPort(index))) {
            if (exited(index)) return false;  // a port taken meanwhile, or a bad flag
            if (std::chrono::steady_clock::now() > deadline) return false;
            std::this_thread::sleep_for(5ms);
        }
        return true;
    }

    /// A probe published on node 1 until every other node's subscriber has one.
    bool waitRouted() {
        using namespace facsimile::stream;
        // The counts outlive the subscriptions that write them (members go in reverse order).
        std::vector<std::unique_ptr<std::atomic<int>>> received;
        std::vector<std::unique_ptr<NatsConnection>> subscribers;
        for (std::size_t i = 1; i < nodes_.size(); ++i) {
            NatsAddress address =
                parseNatsAddress("nats://" + server(static_cast<int>(i)) + "/facsimile.test.ready");
            subscribers.push_back(
                std::make_unique<NatsConnection>(address, NatsConnectionSettings{}));
            received.push_back(std::make_unique<std::atomic<int>>(0));
            std::atomic<int>* count = received.back().get();
            subscribers.back()->subscribe([count](std::string_view) { count->fetch_add(1); });
        }
        NatsConnection publisher(parseNatsAddress("nats://" + server(0) + "/facsimile.test.ready"),
                                 NatsConnectionSettings{});
        const auto deadline = std::chrono::steady_clock::now() + 20s;
        while (std::chrono::steady_clock::now() < deadline) {
            publisher.publish("ready?");
            publisher.flush(2000ms);
            bool all = true;
            for (const auto& count : received) all = all && count->load() > 0;
            if (all) return true;
            std::this_thread::sleep_for(10ms);
        }
        return false;
    }

    std::string program_;
    std::vector<Node> nodes_;
};

}  // namespace nats_fixture
