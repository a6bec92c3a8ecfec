// A Foxglove WebSocket server (subprotocol foxglove.websocket.v1, docs of
// github.com/foxglove/ws-protocol) on websocketpp + Asio, plus plain HTTP on the same port.
//
// On connect a client gets serverInfo and one advertise of every channel given at
// construction; it subscribes and unsubscribes with the protocol's JSON ops and receives each
// published message as binary messageData (opcode 1, subscription id, log time, payload). A
// subscription starts with the channel's last message, if any. Publish never blocks on a
// client: what a client has not taken yet is bounded by max_queued_bytes; a message that would
// exceed it is dropped for that client and counted. Plain HTTP requests (no WebSocket upgrade)
// go to the HTTP handler. A WebSocket without the foxglove.websocket.v1 subprotocol is refused.
// The server runs its own thread; the handler runs on it. No DDS here.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace brids::web {

struct ChannelSpec {
  std::string topic;
  std::string encoding;         // "cdr", "json"
  std::string schema_name;      // "brids::wire::Pose", "foxglove.SceneUpdate"
  std::string schema;           // IDL text, JSON schema
  std::string schema_encoding;  // "omgidl", "jsonschema"
};

struct HttpRequest {
  std::string method;    // "GET", "POST"
  std::string resource;  // path and query: "/api/control?key=e"
};
struct HttpReply {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};
using HttpHandler = std::function<HttpReply(const HttpRequest&)>;

struct ServerCounters {
  std::uint64_t clients = 0;  // connected WebSocket clients now
  std::uint64_t sent = 0;     // messages queued to clients
  std::uint64_t dropped = 0;  // messages dropped because a client was behind
};

class FoxgloveServer {
 public:
  struct Options {
    std::string address = "127.0.0.1";
    std::uint16_t port = 8765;  // 0: any free port (port() tells which)
    std::size_t max_queued_bytes = 1 << 20;
    std::string name = "brids_web";
  };
  // Binds and listens, then serves on its own thread. Channel ids are 1 + the index in
  // 'channels'. Throws std::runtime_error "address:port: why" when it cannot listen.
  FoxgloveServer(Options options, std::vector<ChannelSpec> channels, HttpHandler http);
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  [[nodiscard]] std::uint16_t port() const;
  // Thread-safe. 'channel_id' from the constructor's order (1-based); log time in ns.
  void Publish(std::uint32_t channel_id, std::uint64_t log_time_ns, std::string_view payload);
  // Whether any client subscribes to 'channel_id' (to skip building a message nobody takes).
  [[nodiscard]] bool Subscribed(std::uint32_t channel_id) const;
  [[nodiscard]] ServerCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brids::web
