#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "bench/measurements.hpp"
#include "stream/nats_connection.hpp"

namespace facsimile::bench {

NatsThroughputReport measureNatsThroughput(const stream::NatsAddress& publish_to,
                                           const stream::NatsAddress& subscribe_to,
                                           std::size_t messages, const std::string& packet) {
    using Steady = std::chrono::steady_clock;
    if (messages < 2) throw std::invalid_argument("NATS throughput needs two messages or more");
    std::mutex mutex;
    std::condition_variable all_in;
    std::size_t received = 0;
    std::size_t probes = 0;
    Steady::time_point last{};
    stream::NatsConnection subscriber(subscribe_to, {});
    subscriber.subscribe([&](std::string_view data) {
        std::lock_guard lock(mutex);
        if (data == "probe") {
            ++probes;
        } else {
            ++received;
            last = Steady::now();
        }
        all_in.notify_all();
    });
    stream::NatsConnection publisher(publish_to, {});
    // The subscriber's interest reaches the publisher's node a moment after it subscribes.
    const auto probe_deadline = Steady::now() + std::chrono::seconds(20);
    while (true) {
        publisher.publish("probe");
        publisher.flush(std::chrono::milliseconds(2000));
        std::unique_lock lock(mutex);
        if (all_in.wait_for(lock, std::chrono::milliseconds(10), [&] { return probes > 0; })) break;
        if (Steady::now() > probe_deadline)
            throw std::runtime_error("the subscriber's node never heard the publisher's");
    }
    NatsThroughputReport report;
    report.messages = messages;
    const auto start = Steady::now();
    for (std::size_t i = 0; i < messages; ++i) {
        const std::string text =
            stream::formatNatsMessage({"bench", i + 1, stream::NatsMessage::Type::Key,
                                       static_cast<double>(i) * 0.04, packet});
        report.bytes = text.size();
        publisher.publish(text);
    }
    publisher.flush(std::chrono::milliseconds(10000));
    std::unique_lock lock(mutex);
    // Messages a slow subscriber dropped never come: wait until the count stops growing.
    std::size_t seen = 0;
    while (received < messages) {
        all_in.wait_for(lock, std::chrono::milliseconds(500), [&] { return received == messages; });
        if (received == seen) break;
        seen = received;
    }
    if (received < 2) throw std::runtime_error("the NATS subscriber received nothing");
    report.received = received;
    report.seconds = std::chrono::duration<double>(last - start).count();
    return report;
}

}  // namespace facsimile::bench
