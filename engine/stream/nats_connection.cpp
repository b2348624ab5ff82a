#include "stream/nats_connection.hpp"

#include <nats/nats.h>

#include <vector>

namespace facsimile::stream {

namespace {

/// How long the destructor waits for the library to confirm that no callback will run again.
constexpr auto kCloseWait = std::chrono::seconds(5);

std::string joinedUrls(const std::vector<std::string>& urls) {
    std::string text;
    for (const std::string& url : urls) text += (text.empty() ? "" : ", ") + url;
    return text;
}

/// The library's reason for `status`, with its last error's detail when it has one.
std::string natsReason(natsStatus status) {
    std::string text = natsStatus_GetText(status);
    natsStatus last = NATS_OK;
    const char* last_error = nats_GetLastError(&last);
    std::string_view detail = last_error ? last_error : "";
    // The library's detail starts with its source position, "(conn.c:2088): ": not for users.
    if (!detail.empty() && detail.front() == '(')
        if (const std::size_t end = detail.find("): "); end != std::string_view::npos)
            detail.remove_prefix(end + 3);
    if (!detail.empty() && text.find(detail) == std::string::npos)
        text += " (" + std::string(detail) + ")";
    return text;
}

void natsCheck(natsStatus status, const std::string& what) {
    if (status != NATS_OK) throw NatsError(what + ": " + natsReason(status));
}

}  // namespace

NatsConnection::NatsConnection(const NatsAddress& address, NatsConnectionSettings settings,
                               LogSink sink)
    : address_(address),
      servers_text_(joinedUrls(natsServerUrls(address))),
      sink_(std::move(sink)) {
    const std::vector<std::string> urls = natsServerUrls(address_);
    std::vector<const char*> pointers;
    for (const std::string& url : urls) pointers.push_back(url.c_str());
    const std::string failure = "cannot connect to NATS at " + servers_text_;
    natsCheck(natsOptions_Create(&options_), failure);
    auto configure = [&](natsStatus status) {
        if (status == NATS_OK) return;
        natsOptions_Destroy(options_);
        options_ = nullptr;
        natsCheck(status, failure);
    };
    configure(natsOptions_SetServers(options_, pointers.data(), static_cast<int>(pointers.size())));
    // The order given is the order of preference: the first member that answers.
    configure(natsOptions_SetNoRandomize(options_, true));
    configure(natsOptions_SetTimeout(options_, settings.connect_timeout.count()));
    configure(natsOptions_SetReconnectWait(options_, settings.reconnect_wait.count()));
    configure(natsOptions_SetMaxReconnect(options_, settings.max_reconnects));
    configure(natsOptions_SetName(options_, settings.name.c_str()));
    configure(natsOptions_SetDisconnectedCB(options_, &NatsConnection::onDisconnected, this));
    configure(natsOptions_SetReconnectedCB(options_, &NatsConnection::onReconnected, this));
    configure(natsOptions_SetClosedCB(options_, &NatsConnection::onClosed, this));
    const natsStatus status = natsConnection_Connect(&connection_, options_);
    if (status != NATS_OK) {
        const std::string why = natsReason(status);
        natsConnection_Destroy(connection_);  // null-safe
        connection_ = nullptr;
        natsOptions_Destroy(options_);
        options_ = nullptr;
        throw NatsError(failure + ": " + why);
    }
}

NatsConnection::~NatsConnection() {
    if (subscription_) {
        natsSubscription_Unsubscribe(subscription_);
        std::unique_lock lock(done_mutex_);
        done_.wait_for(lock, kCloseWait, [this] { return subscription_complete_; });
    }
    if (connection_) {
        natsConnection_Close(connection_);
        std::unique_lock lock(done_mutex_);
        done_.wait_for(lock, kCloseWait, [this] { return closed_; });
    }
    natsSubscription_Destroy(subscription_);
    natsConnection_Destroy(connection_);
    natsOptions_Destroy(options_);
}

void NatsConnection::publish(std::string_view data) {
    natsCheck(natsConnection_Publish(connection_, address_.subject.c_str(), data.data(),
                                     static_cast<int>(data.size())),
              "cannot publish on '" + address_.subject + "' at " + servers_text_);
}

void NatsConnection::flush(std::chrono::milliseconds timeout) {
    natsCheck(natsConnection_FlushTimeout(connection_, timeout.count()),
              "cannot flush '" + address_.subject + "' to " + servers_text_);
}

void NatsConnection::subscribe(MessageHandler handler) {
    if (subscription_) throw NatsError("already subscribed to '" + address_.subject + "'");
    handler_ = std::move(handler);
    const std::string failure =
        "cannot subscribe to '" + address_.subject + "' at " + servers_text_;
    natsCheck(natsConnection_Subscribe(&subscription_, connection_, address_.subject.c_str(),
                                       &NatsConnection::onMessage, this),
              failure);
    natsCheck(natsSubscription_SetOnCompleteCB(subscription_,
                                               &NatsConnection::onSubscriptionComplete, this),
              failure);
    // Room for a few seconds of a busy subject; past it the library counts drops (dropped()).
    natsCheck(natsSubscription_SetPendingLimits(subscription_, 65536, 64 * 1024 * 1024), failure);
    // The subscription is known to the server before anyone relies on it.
    natsCheck(natsConnection_FlushTimeout(connection_, 2000), failure);
}

std::string NatsConnection::connectedUrl() const {
    char buffer[256] = {};
    if (natsConnection_GetConnectedUrl(connection_, buffer, sizeof buffer) != NATS_OK) return "";
    return buffer;
}

std::uint64_t NatsConnection::dropped() const {
    int64_t messages = 0;
    if (!subscription_ || natsSubscription_GetDropped(subscription_, &messages) != NATS_OK)
        return 0;
    return static_cast<std::uint64_t>(messages);
}

void NatsConnection::log(const std::string& line) {
    std::lock_guard lock(sink_mutex_);
    if (sink_) sink_(line);
}

void NatsConnection::onDisconnected(natsConnection*, void* closure) {
    auto* self = static_cast<NatsConnection*>(closure);
    self->log("NATS: disconnected from " + self->servers_text_ + "; reconnecting");
}

void NatsConnection::onReconnected(natsConnection* connection, void* closure) {
    auto* self = static_cast<NatsConnection*>(closure);
    self->reconnects_.fetch_add(1);
    char buffer[256] = {};
    natsConnection_GetConnectedUrl(connection, buffer, sizeof buffer);
    self->log(std::string("NATS: reconnected to ") + buffer);
}

void NatsConnection::onClosed(natsConnection*, void* closure) {
    auto* self = static_cast<NatsConnection*>(closure);
    std::lock_guard lock(self->done_mutex_);
    self->closed_ = true;
    self->done_.notify_all();
}

void NatsConnection::onMessage(natsConnection*, natsSubscription*, natsMsg* message,
                               void* closure) {
    auto* self = static_cast<NatsConnection*>(closure);
    const std::string_view data(natsMsg_GetData(message),
                                static_cast<std::size_t>(natsMsg_GetDataLength(message)));
    try {
        self->handler_(data);
    } catch (const std::exception& error) {
        // A handler that throws is a bug; the library's thread must not see it.
        self->log(std::string("internal error handling a NATS message: ") + error.what());
    }
    natsMsg_Destroy(message);
}

void NatsConnection::onSubscriptionComplete(void* closure) {
    auto* self = static_cast<NatsConnection*>(closure);
    std::lock_guard lock(self->done_mutex_);
    self->subscription_complete_ = true;
    self->done_.notify_all();
}

}  // namespace facsimile::stream
