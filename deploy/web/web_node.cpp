#include "deploy/web/web_node.hpp"

#include <chrono>
#include <nlohmann/json.hpp>

#include "deploy/recorder/topic_set.hpp"
#include "deploy/web/web_assets.hpp"

namespace brids::web {

namespace {

using namespace std::chrono_literals;

constexpr std::string_view kSceneTopic = "brids/scene";
constexpr auto kPollPeriod = 20ms;

// Streams (a sample per frame or faster) are read best-effort: the node loses what it cannot
// take instead of making a reliable writer wait for it. Commands and latched state (episode
// control, e-stop, statistics, tables, records) are rare and read reliably, so a dashboard
// opened mid-run still gets the episode table.
bool IsStream(dds::QosProfile p) {
  return p == dds::QosProfile::kPose || p == dds::QosProfile::kFrame ||
         p == dds::QosProfile::kTruth || p == dds::QosProfile::kAction ||
         p == dds::QosProfile::kTelemetry;
}

dds::QosOptions ReaderOptions(const dds::NodeContext& ctx, dds::QosProfile profile) {
  dds::QosOptions o = ctx.qos_options();
  o.best_effort = IsStream(profile);
  return o;
}

template <typename T>
dds::Reader<T> Observe(const dds::NodeContext& ctx, const dds::TopicDef<T>& topic) {
  return dds::Reader<T>(ctx.participant(), topic, ReaderOptions(ctx, topic.profile));
}

std::uint64_t NowNs() { return static_cast<std::uint64_t>(dds::StampNowNs()); }

HttpReply Json(int status, const nlohmann::json& j) {
  return {status, "application/json", j.dump()};
}

// The value of 'name' in a query string "a=1&key=e".
std::string QueryValue(const std::string& query, const std::string& name) {
  std::size_t at = 0;
  while (at <= query.size()) {
    const std::size_t end = std::min(query.find('&', at), query.size());
    const std::string pair = query.substr(at, end - at);
    if (pair.rfind(name + "=", 0) == 0) return pair.substr(name.size() + 1);
    at = end + 1;
  }
  return {};
}

}  // namespace

WebNode::WebNode(dds::NodeContext& ctx)
    : ctx_(ctx),
      settings_(ctx.config().web()),
      poses_(Observe(ctx, dds::kPoseTopic)),
      frames_(Observe(ctx, dds::kFrameTopic)),
      episodes_(Observe(ctx, dds::kEpisodeTopic)),
      stats_(Observe(ctx, dds::kEpisodeStatsTopic)),
      records_(Observe(ctx, dds::kEpisodeRecordTopic)),
      estop_(ctx, "the run"),
      view_(ctx.config()) {
  std::vector<ChannelSpec> channels;
  record::ForEachTopic([&](const auto& topic) {
    RawChannel c;
    c.reader = std::make_unique<dds::RawReader>(ctx.participant(), topic,
                                                ReaderOptions(ctx, topic.profile));
    channels.push_back({std::string(topic.name), "cdr", std::string(c.reader->type_name()),
                        std::string(dds::WireIdlText()), "omgidl"});
    c.id = static_cast<std::uint32_t>(channels.size());
    raw_.push_back(std::move(c));
  });
  channels.push_back({std::string(kSceneTopic), "json", "foxglove.SceneUpdate",
                      std::string(RunView::SceneSchema()), "jsonschema"});
  scene_channel_ = static_cast<std::uint32_t>(channels.size());
  if (settings_.control()) {
    teleop::OperatorSettings s;
    s.robots = static_cast<int>(std::max<std::uint32_t>(1, ctx.config().episode().agents()));
    op_.emplace(s);
    bus_.emplace(ctx, settings_.source_id(), "web");
  }
  if (settings_.port() > 65535) throw config::ConfigError("web.port must be 0..65535");
  FoxgloveServer::Options o;
  o.address = settings_.address();
  o.port = static_cast<std::uint16_t>(settings_.port());
  o.max_queued_bytes = static_cast<std::size_t>(settings_.client_queue_kib()) * 1024;
  o.name = "brids_web (" + ctx.node_name() + ", domain " + std::to_string(ctx.domain_id()) + ")";
  try {
    server_ = std::make_unique<FoxgloveServer>(o, std::move(channels),
                                               [this](const HttpRequest& r) { return Http(r); });
  } catch (const std::runtime_error& e) {
    throw config::ConfigError(std::string("web.address/web.port: ") + e.what());
  }
}

WebNode::~WebNode() { server_.reset(); }

HttpReply WebNode::Http(const HttpRequest& request) {
  const std::string& res = request.resource;
  const std::string path = res.substr(0, res.find('?'));
  const std::string query = path.size() < res.size() ? res.substr(path.size() + 1) : "";
  if (request.method == "GET" && (path == "/" || path == "/index.html")) {
    return {200, "text/html; charset=utf-8", std::string(DashboardHtml())};
  }
  if (request.method == "GET" && path == "/dashboard.js") {
    return {200, "text/javascript; charset=utf-8", std::string(DashboardJs())};
  }
  if (request.method == "GET" && path == "/api/state") {
    const ServerCounters c = server_ ? server_->counters() : ServerCounters{};
    const nlohmann::json extra = {{"control", settings_.control()},
                                  {"clients", c.clients},
                                  {"sent", c.sent},
                                  {"dropped", c.dropped}};
    std::lock_guard lock(mutex_);
    nlohmann::json with_message = extra;
    with_message["message"] = last_message_;
    return {200, "application/json", view_.StateJson(with_message.dump())};
  }
  if (path == "/api/control") {
    if (request.method != "POST") return Json(405, {{"error", "POST /api/control?key=s|a|e|c"}});
    return Control(query);
  }
  return Json(404, {{"error", "no such page: " + path}});
}

HttpReply WebNode::Control(const std::string& query) {
  if (!op_ || !bus_) {
    return Json(403,
                {{"error", "operator control is off: start brids_web with web.control: true"}});
  }
  const std::string key = QueryValue(query, "key");
  if (key != "s" && key != "a" && key != "e" && key != "c") {
    return Json(400, {{"error",
                       "key must be s (start episode), a (abort), e (engage e-stop) or "
                       "c (clear e-stop), not '" +
                           key + "'"}});
  }
  std::lock_guard lock(mutex_);
  const teleop::Reaction r = op_->Handle({teleop::KeyKind::kChar, key[0], key});
  last_message_ = bus_->Describe(r);
  bus_->Send(r.requests);
  ctx_.log().info("dashboard '{}': {}", key, last_message_);
  return Json(200, {{"message", last_message_}, {"requests", r.requests.size()}});
}

void WebNode::Poll() {
  const std::uint64_t now = NowNs();
  for (RawChannel& c : raw_) {
    for (const dds::RawSample& s : c.reader->Take()) {
      if (!s.info.valid) continue;  // instance-state changes carry no sample
      server_->Publish(c.id, now,
                       std::string_view(reinterpret_cast<const char*>(s.cdr.data()), s.cdr.size()));
    }
  }
  const dds::EStopLatch& latch = estop_.latch();
  std::lock_guard lock(mutex_);
  for (auto& s : poses_.Take()) {
    if (s.info.valid) view_.OnPose(s.data);
  }
  for (auto& s : frames_.Take()) {
    if (s.info.valid) view_.OnFrame(s.data);
  }
  for (auto& s : episodes_.Take()) {
    if (s.info.valid) view_.OnEpisode(s.data);
  }
  for (auto& s : stats_.Take()) {
    if (s.info.valid) view_.OnStats(s.data);
  }
  for (auto& s : records_.Take()) {
    if (s.info.valid) view_.OnRecord(s.data);
  }
  estop_.Update();
  view_.SetEStop({latch.engaged(), latch.reason()});
}

int WebNode::Run() {
  ctx_.log().info(
      "serving http://{}:{}/ (dashboard) and ws://{}:{} (foxglove.websocket.v1): {} "
      "channels, operator control {}",
      settings_.address(), server_->port(), settings_.address(), server_->port(), raw_.size() + 1,
      settings_.control() ? "ON" : "off");
  const auto scene_period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(settings_.scene_period_s()));
  auto next_scene = std::chrono::steady_clock::now();
  dds::WaitSet waitset = ctx_.MakeWaitSet();
  while (!ctx_.StopRequested()) {
    waitset.Wait(dds::In(kPollPeriod));  // wakes at once on a stop
    Poll();
    if (std::chrono::steady_clock::now() >= next_scene) {
      next_scene = std::chrono::steady_clock::now() + scene_period;
      if (server_->Subscribed(scene_channel_)) {
        std::string scene;
        {
          std::lock_guard lock(mutex_);
          scene = view_.SceneJson(dds::StampNowNs());
        }
        server_->Publish(scene_channel_, NowNs(), scene);
      }
    }
  }
  const ServerCounters c = server_->counters();
  ctx_.log().info("stopped: {} messages sent to clients, {} dropped (a client was behind)", c.sent,
                  c.dropped);
  return 0;
}

}  // namespace brids::web
