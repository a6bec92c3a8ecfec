// FoxgloveServer against a hand-written WebSocket client on a plain POSIX socket (no
// websocketpp on this side): the handshake selects foxglove.websocket.v1, serverInfo and
// advertise come first, a subscription's messages arrive as messageData (opcode 1, subscription
// id, log time, payload, little endian), and a client that stops reading loses messages, which
// are counted, while Publish never waits for it. Loopback only, port 0.
#include "deploy/web/foxglove_server.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

namespace brids::web {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

struct WsFrame {
  int opcode = 0;
  std::string payload;
};

class RawClient {
 public:
  RawClient(std::uint16_t port, const std::string& protocol, int receive_buffer = 0) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    if (receive_buffer > 0) {
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    }
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    const std::string request =
        "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" +
        (protocol.empty() ? "" : "Sec-WebSocket-Protocol: " + protocol + "\r\n") + "\r\n";
    SendAll(request);
  }
  ~RawClient() { close(fd_); }
  [[nodiscard]] bool connected() const { return connected_; }

  // The HTTP response head (up to the blank line), or "" after 5 s.
  std::string ResponseHead() {
    while (buffer_.find("\r\n\r\n") == std::string::npos) {
      if (!Fill(Clock::now() + 5s)) return "";
    }
    const std::size_t end = buffer_.find("\r\n\r\n") + 4;
    std::string head = buffer_.substr(0, end);
    buffer_.erase(0, end);
    return head;
  }

  // A masked text frame, as a client must send.
  void SendText(const std::string& text) {
    std::string f;
    f.push_back(static_cast<char>(0x81));
    if (text.size() < 126) {
      f.push_back(static_cast<char>(0x80 | text.size()));
    } else {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>(text.size() >> 8));
      f.push_back(static_cast<char>(text.size() & 0xff));
    }
    const char mask[4] = {0x12, 0x34, 0x56, 0x78};
    f.append(mask, 4);
    for (std::size_t k = 0; k < text.size(); ++k)
      f.push_back(static_cast<char>(text[k] ^ mask[k % 4]));
    SendAll(f);
  }

  // The next frame from the server (unmasked), or nullopt after 5 s.
  std::optional<WsFrame> Next() {
    const auto deadline = Clock::now() + 5s;
    for (;;) {
      if (buffer_.size() >= 2) {
        const auto b = [&](std::size_t k) { return static_cast<unsigned char>(buffer_[k]); };
        std::size_t at = 2;
        std::uint64_t length = b(1) & 0x7f;
        if (length == 126 && buffer_.size() >= 4) {
          length = (std::uint64_t{b(2)} << 8) | b(3);
          at = 4;
        } else if (length == 127 && buffer_.size() >= 10) {
          length = 0;
          for (int k = 0; k < 8; ++k) length = (length << 8) | b(2 + k);
          at = 10;
        } else if (length >= 126) {
          at = 0;  // the extended length has not arrived yet
        }
        if (at > 0 && buffer_.size() >= at + length) {
          WsFrame f{b(0) & 0x0f, buffer_.substr(at, length)};
          buffer_.erase(0, at + length);
          return f;
        }
      }
      if (!Fill(deadline)) return std::nullopt;
    }
  }

 private:
  void SendAll(const std::string& s) {
    std::size_t at = 0;
    while (at < s.size()) {
      const ssize_t n = send(fd_, s.data() + at, s.size() - at, MSG_NOSIGNAL);
      if (n <= 0) return;
      at += static_cast<std::size_t>(n);
    }
  }
  bool Fill(Clock::time_point deadline) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    char buf[65536];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return false;
    buffer_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  int fd_ = -1;
  bool connected_ = false;
  std::string buffer_;
};

std::vector<ChannelSpec> TwoChannels() {
  return {{"brids/pose", "cdr", "brids::wire::Pose", "module brids {};", "omgidl"},
          {"brids/scene", "json", "foxglove.SceneUpdate", "{}", "jsonschema"}};
}

FoxgloveServer::Options Loopback(std::size_t max_queued) {
  FoxgloveServer::Options o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.max_queued_bytes = max_queued;
  return o;
}

bool WaitSubscribed(const FoxgloveServer& s, std::uint32_t channel) {
  const auto deadline = Clock::now() + 5s;
  while (!s.Subscribed(channel)) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST(FoxgloveServer, HandshakeInfoAdvertiseAndMessageData) {
  FoxgloveServer server(Loopback(1 << 20), TwoChannels(), nullptr);
  RawClient c(server.port(), "foxglove.websocket.v1");
  ASSERT_TRUE(c.connected());
  const std::string head = c.ResponseHead();
  EXPECT_NE(head.find(" 101 "), std::string::npos) << head;
  EXPECT_NE(head.find("Sec-WebSocket-Protocol: foxglove.websocket.v1"), std::string::npos) << head;
  const auto info = c.Next();
  ASSERT_TRUE(info);
  EXPECT_EQ(nlohmann::json::parse(info->payload)["op"], "serverInfo");
  const auto adv = c.Next();
  ASSERT_TRUE(adv);
  const auto a = nlohmann::json::parse(adv->payload);
  ASSERT_EQ(a["op"], "advertise");
  ASSERT_EQ(a["channels"].size(), 2u);
  EXPECT_EQ(a["channels"][0]["id"], 1);
  EXPECT_EQ(a["channels"][0]["schemaName"], "brids::wire::Pose");
  EXPECT_EQ(a["channels"][1]["schemaEncoding"], "jsonschema");

  c.SendText(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":2}]})");
  ASSERT_TRUE(WaitSubscribed(server, 2));
  EXPECT_FALSE(server.Subscribed(1));
  server.Publish(1, 5, "not subscribed");
  server.Publish(2, 0x0102030405060708ull, "hello");
  const auto m = c.Next();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->opcode, 2);  // binary
  const std::string want =
      std::string("\x01\x07\x00\x00\x00\x08\x07\x06\x05\x04\x03\x02\x01", 13) + "hello";
  EXPECT_EQ(m->payload, want);

  c.SendText(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":1}]})");  // id in use
  const auto status = c.Next();
  ASSERT_TRUE(status);
  const auto s = nlohmann::json::parse(status->payload);
  EXPECT_EQ(s["op"], "status");
  EXPECT_NE(s["message"].get<std::string>().find("in use"), std::string::npos);
}

TEST(FoxgloveServer, AWebSocketWithoutTheSubprotocolIsRefused) {
  FoxgloveServer server(Loopback(1 << 20), TwoChannels(), nullptr);
  RawClient c(server.port(), "");
  ASSERT_TRUE(c.connected());
  const std::string head = c.ResponseHead();
  EXPECT_NE(head.find(" 400 "), std::string::npos) << head;
}

TEST(FoxgloveServer, AClientThatStopsReadingLosesMessagesAndPublishNeverWaits) {
  constexpr std::size_t kLimit = 64 * 1024;
  FoxgloveServer server(Loopback(kLimit), TwoChannels(), nullptr);
  RawClient c(server.port(), "foxglove.websocket.v1", /*receive_buffer=*/4096);
  ASSERT_TRUE(c.connected());
  ASSERT_FALSE(c.ResponseHead().empty());
  c.SendText(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
  ASSERT_TRUE(WaitSubscribed(server, 1));
  // The client reads nothing more: 200 messages of 32 KiB (6.4 MB) cannot all wait for it.
  const std::string payload(32 * 1024, 'x');
  const auto start = Clock::now();
  for (int k = 0; k < 200; ++k) server.Publish(1, static_cast<std::uint64_t>(k), payload);
  const auto took = Clock::now() - start;
  const ServerCounters n = server.counters();
  EXPECT_EQ(n.clients, 1u);
  EXPECT_EQ(n.sent + n.dropped, 200u);
  EXPECT_GT(n.dropped, 100u) << "sent " << n.sent;
  EXPECT_LT(took, 2s) << "Publish waited for the client";
}

}  // namespace
}  // namespace brids::web
