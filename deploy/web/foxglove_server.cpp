#include "deploy/web/foxglove_server.hpp"

#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace brids::web {

namespace {

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kMessageData = 0x01;

using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using nlohmann::json;

void PutLe(std::string& out, std::uint64_t v, int bytes) {
  for (int k = 0; k < bytes; ++k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

std::string Frame(std::uint32_t subscription, std::uint64_t log_time_ns, std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(static_cast<char>(kMessageData));
  PutLe(out, subscription, 4);
  PutLe(out, log_time_ns, 8);
  out.append(payload);
  return out;
}

json Status(int level, const std::string& message) {
  return {{"op", "status"}, {"level", level}, {"message", message}};
}

}  // namespace

struct FoxgloveServer::Impl {
  struct Client {
    std::map<std::uint32_t, std::uint32_t> channel_of;  // subscription id -> channel id
  };
  Options options;
  std::vector<ChannelSpec> channels;
  HttpHandler http;
  Server server;
  std::thread thread;
  mutable std::mutex mutex;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::map<std::uint32_t, std::pair<std::uint64_t, std::string>> last;  // channel -> message
  ServerCounters counters;
  std::uint16_t port = 0;

  // Sends 'frame' to 'hdl' unless that client has max_queued_bytes waiting (mutex held).
  void SendLocked(const Hdl& hdl, const std::string& frame) {
    websocketpp::lib::error_code ec;
    auto con = server.get_con_from_hdl(hdl, ec);
    if (ec) return;
    if (con->get_buffered_amount() + frame.size() > options.max_queued_bytes) {
      ++counters.dropped;
      return;
    }
    con->send(frame, websocketpp::frame::opcode::binary);
    ++counters.sent;
  }

  void SendText(const Hdl& hdl, const json& j) {
    websocketpp::lib::error_code ec;
    server.send(hdl, j.dump(), websocketpp::frame::opcode::text, ec);
  }

  void OnOpen(const Hdl& hdl) {
    json info = {{"op", "serverInfo"},
                 {"name", options.name},
                 {"capabilities", json::array()},
                 {"supportedEncodings", json::array()},
                 {"metadata", json::object()},
                 {"sessionId", std::to_string(reinterpret_cast<std::uintptr_t>(this))}};
    json advertise = {{"op", "advertise"}, {"channels", json::array()}};
    for (std::size_t k = 0; k < channels.size(); ++k) {
      const ChannelSpec& c = channels[k];
      advertise["channels"].push_back({{"id", k + 1},
                                       {"topic", c.topic},
                                       {"encoding", c.encoding},
                                       {"schemaName", c.schema_name},
                                       {"schema", c.schema},
                                       {"schemaEncoding", c.schema_encoding}});
    }
    {
      std::lock_guard lock(mutex);
      clients[hdl];
      counters.clients = clients.size();
    }
    SendText(hdl, info);
    SendText(hdl, advertise);
  }

  void OnClose(const Hdl& hdl) {
    std::lock_guard lock(mutex);
    clients.erase(hdl);
    counters.clients = clients.size();
  }

  void OnMessage(const Hdl& hdl, const Server::message_ptr& msg) {
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      SendText(hdl, Status(1, "binary client messages are not supported (no clientPublish)"));
      return;
    }
    try {
      Handle(hdl, json::parse(msg->get_payload(), nullptr, false));
    } catch (const std::exception& e) {  // a field of the wrong type
      SendText(hdl, Status(2, std::string("bad message: ") + e.what()));
    }
  }

  void Handle(const Hdl& hdl, const json& j) {
    if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      SendText(hdl, Status(2, "not a JSON object with an op"));
      return;
    }
    const std::string op = j["op"];
    std::vector<std::string> problems;
    std::lock_guard lock(mutex);
    auto it = clients.find(hdl);
    if (it == clients.end()) return;
    Client& client = it->second;
    if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
      for (const auto& s : j["subscriptions"]) {
        if (!s.is_object() || !s.contains("id") || !s.contains("channelId") ||
            !s["id"].is_number_unsigned() || !s["channelId"].is_number_unsigned()) {
          problems.push_back("subscribe: each subscription needs id and channelId");
          continue;
        }
        const auto id = s["id"].get<std::uint32_t>();
        const auto channel = s["channelId"].get<std::uint32_t>();
        if (channel < 1 || channel > channels.size()) {
          problems.push_back("subscribe: no channel " + std::to_string(channel));
        } else if (client.channel_of.count(id) != 0) {
          problems.push_back("subscribe: subscription id " + std::to_string(id) + " is in use");
        } else {
          client.channel_of[id] = channel;
          if (const auto l = last.find(channel); l != last.end()) {
            SendLocked(hdl, Frame(id, l->second.first, l->second.second));
          }
        }
      }
    } else if (op == "unsubscribe" && j.contains("subscriptionIds") &&
               j["subscriptionIds"].is_array()) {
      for (const auto& id : j["subscriptionIds"]) {
        if (id.is_number_unsigned()) client.channel_of.erase(id.get<std::uint32_t>());
      }
    } else {
      problems.push_back("unsupported op '" + op + "' (or its fields are missing)");
    }
    for (const auto& p : problems) SendText(hdl, Status(1, p));
  }

  void OnHttp(const Hdl& hdl) {
    auto con = server.get_con_from_hdl(hdl);
    HttpReply reply{404, "text/plain", "not found\n"};
    try {
      if (http) reply = http({con->get_request().get_method(), con->get_resource()});
    } catch (const std::exception& e) {
      reply = {500, "text/plain", std::string("brids_web: ") + e.what() + "\n"};
    }
    con->set_status(static_cast<websocketpp::http::status_code::value>(reply.status));
    con->append_header("Content-Type", reply.content_type);
    con->append_header("Cache-Control", "no-store");
    con->set_body(reply.body);
  }

  bool Validate(const Hdl& hdl) {
    auto con = server.get_con_from_hdl(hdl);
    for (const auto& p : con->get_requested_subprotocols()) {
      if (p == kSubprotocol) {
        con->select_subprotocol(kSubprotocol);
        return true;
      }
    }
    con->set_status(websocketpp::http::status_code::bad_request);
    con->set_body(std::string("this server speaks the WebSocket subprotocol ") + kSubprotocol +
                  " only\n");
    return false;
  }
};

FoxgloveServer::FoxgloveServer(Options options, std::vector<ChannelSpec> channels, HttpHandler http)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = std::move(options);
  m.channels = std::move(channels);
  m.http = std::move(http);
  m.server.clear_access_channels(websocketpp::log::alevel::all);
  m.server.clear_error_channels(websocketpp::log::elevel::all);
  m.server.init_asio();
  m.server.set_reuse_addr(true);
  m.server.set_open_handler([&m](Hdl h) { m.OnOpen(h); });
  m.server.set_close_handler([&m](Hdl h) { m.OnClose(h); });
  m.server.set_fail_handler([&m](Hdl h) { m.OnClose(h); });
  m.server.set_message_handler([&m](Hdl h, Server::message_ptr msg) { m.OnMessage(h, msg); });
  m.server.set_http_handler([&m](Hdl h) { m.OnHttp(h); });
  m.server.set_validate_handler([&m](Hdl h) { return m.Validate(h); });
  const std::string where = m.options.address + ":" + std::to_string(m.options.port);
  asio::error_code aec;
  const auto address = asio::ip::make_address(m.options.address, aec);
  if (aec) throw std::runtime_error(where + ": not an IP address: " + aec.message());
  websocketpp::lib::error_code ec;
  m.server.listen(asio::ip::tcp::endpoint(address, m.options.port), ec);
  if (ec) throw std::runtime_error(where + ": cannot listen: " + ec.message());
  m.server.start_accept(ec);
  if (ec) throw std::runtime_error(where + ": cannot accept: " + ec.message());
  m.port = m.server.get_local_endpoint(aec).port();
  m.thread = std::thread([&m] { m.server.run(); });
}

FoxgloveServer::~FoxgloveServer() {
  Impl& m = *impl_;
  websocketpp::lib::error_code ec;
  m.server.stop_listening(ec);
  std::vector<Hdl> open;
  {
    std::lock_guard lock(m.mutex);
    for (const auto& [h, c] : m.clients) open.push_back(h);
  }
  for (const Hdl& h : open) m.server.close(h, websocketpp::close::status::going_away, "bye", ec);
  m.server.stop();
  if (m.thread.joinable()) m.thread.join();
}

std::uint16_t FoxgloveServer::port() const { return impl_->port; }

void FoxgloveServer::Publish(std::uint32_t channel_id, std::uint64_t log_time_ns,
                             std::string_view payload) {
  Impl& m = *impl_;
  std::lock_guard lock(m.mutex);
  m.last[channel_id] = {log_time_ns, std::string(payload)};
  for (const auto& [hdl, client] : m.clients) {
    for (const auto& [sub, channel] : client.channel_of) {
      if (channel == channel_id) m.SendLocked(hdl, Frame(sub, log_time_ns, payload));
    }
  }
}

bool FoxgloveServer::Subscribed(std::uint32_t channel_id) const {
  std::lock_guard lock(impl_->mutex);
  for (const auto& [hdl, client] : impl_->clients) {
    for (const auto& [sub, channel] : client.channel_of) {
      if (channel == channel_id) return true;
    }
  }
  return false;
}

ServerCounters FoxgloveServer::counters() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

}  // namespace brids::web
