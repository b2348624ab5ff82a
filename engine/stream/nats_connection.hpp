#pragma once
// A connection to a NATS cluster through the official C client (libnats): connect to the first
// member that answers, reconnect to any member (those listed, and those the cluster announces)
// when the one in use goes, publish, and subscribe to one subject.
//
// Threading: the library runs its own threads. Connection events (disconnected, reconnected,
// closed) reach the log sink on the library's event thread; a subscription's messages reach its
// handler on the subscription's own delivery thread, one at a time. publish() may be called from
// any one thread at a time. The destructor unsubscribes, closes, and waits until no handler can
// run any more.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>

#include "stream/nats_stream.hpp"

struct __natsConnection;
struct __natsSubscription;
struct __natsOptions;
struct __natsMsg;

namespace facsimile::stream {

/// A NATS operation that failed; the message names the servers or the subject, and the
/// library's reason.
class NatsError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

struct NatsConnectionSettings {
    /// Each connect attempt (and the whole first connect) gives up after this long.
    std::chrono::milliseconds connect_timeout{2000};
    /// Between reconnect attempts to the same member; the library tries the others meanwhile.
    std::chrono::milliseconds reconnect_wait{100};
    /// Reconnect attempts per member before the connection is given up; -1 never gives up.
    int max_reconnects = -1;
    std::string name = "facsimile";  ///< the client's name, as the server's monitoring shows it
};

class NatsConnection {
  public:
    using LogSink = std::function<void(const std::string& line)>;
    using MessageHandler = std::function<void(std::string_view data)>;

    /// Connects to the first of `address.servers` that answers. Throws NatsError "cannot connect
    /// to NATS at nats://a:4222, nats://b:4222: REASON".
    NatsConnection(const NatsAddress& address, NatsConnectionSettings settings, LogSink sink = {});
    ~NatsConnection();
    NatsConnection(const NatsConnection&) = delete;
    NatsConnection& operator=(const NatsConnection&) = delete;

    /// Sends `data` on the address's subject. While reconnecting, the library buffers it.
    /// Throws NatsError when the connection is closed or the buffer is full.
    void publish(std::string_view data);
    /// Waits until the server has everything published so far. Throws NatsError.
    void flush(std::chrono::milliseconds timeout);
    /// Subscribes to the address's subject; `handler` gets every message's data. Once per
    /// connection. Throws NatsError.
    void subscribe(MessageHandler handler);

    /// "nats://127.0.0.1:4223", the member in use now; "" while disconnected.
    std::string connectedUrl() const;
    /// Times the connection was lost and made again with some member.
    std::uint64_t reconnects() const { return reconnects_.load(); }
    /// Messages the library dropped because the handler fell behind (a slow consumer).
    std::uint64_t dropped() const;
    const NatsAddress& address() const { return address_; }

  private:
    static void onDisconnected(__natsConnection* connection, void* closure);
    static void onReconnected(__natsConnection* connection, void* closure);
    static void onClosed(__natsConnection* connection, void* closure);
    static void onMessage(__natsConnection*, __natsSubscription*, __natsMsg* message,
                          void* closure);
    static void onSubscriptionComplete(void* closure);
    void log(const std::string& line);

    const NatsAddress address_;
    const std::string servers_text_;
    LogSink sink_;
    std::mutex sink_mutex_;
    MessageHandler handler_;  ///< set once, before the subscription exists
    __natsOptions* options_{nullptr};
    __natsConnection* connection_{nullptr};
    __natsSubscription* subscription_{nullptr};
    std::atomic<std::uint64_t> reconnects_{0};

    std::mutex done_mutex_;
    std::condition_variable done_;
    bool closed_{false};                 ///< the library's closed callback has run
    bool subscription_complete_{false};  ///< no message handler will run any more
};

}  // namespace facsimile::stream
