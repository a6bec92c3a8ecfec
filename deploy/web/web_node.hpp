// brids_web: a live run for Foxglove Studio / Lichtblick and for a browser (issue 17 items 2,
// 3; deploy/web/README.md).
//
// Joins the domain as an observer and serves, on web.address:web.port (127.0.0.1:8765):
//   - the Foxglove WebSocket protocol (foxglove.websocket.v1): every BRIDS topic a channel
//     whose messages are the samples' CDR bytes as Cyclone carries them (encoding "cdr",
//     schema the IDL text of idl/wire/brids.idl, schemaEncoding "omgidl", schemaName the fully
//     qualified IDL type from the topic's reader, as in an MCAP recording), plus "brids/scene"
//     (foxglove.SceneUpdate in JSON): arena, goal, robots with headings and ids, the beetle
//     and its trail;
//   - over plain HTTP on the same port, the dashboard (GET /), its state (GET /api/state) and,
//     with web.control, the operator's controls (POST /api/control?key=s|a|e|c), which go
//     through teleop's state machine and publisher (agents/teleop), so they act as its keys.
// It never holds the run back: stream topics are read best-effort and polled (a sample it
// misses is lost to it only), and a slow client loses messages (counted) instead of queueing
// them beyond web.client_queue_kib.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "agents/teleop/operator.hpp"
#include "agents/teleop/operator_bus.hpp"
#include "deploy/web/foxglove_server.hpp"
#include "deploy/web/run_view.hpp"
#include "idl/dds/estop.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/raw_cdr.hpp"

namespace brids::web {

class WebNode {
 public:
  static constexpr std::string_view kKind = "web";
  static constexpr std::string_view kExamples =
      "brids_web --config deploy/config/sim_local.pbtxt\n"
      "brids_web --config deploy/config/sim_realtime.pbtxt --set web.control=true\n"
      "brids_web --config deploy/config/sim_local.pbtxt --set 'web.address=\"0.0.0.0\"' --set "
      "web.port=9000\n";
  explicit WebNode(dds::NodeContext& ctx);
  ~WebNode();
  int Run();

 private:
  struct RawChannel {
    std::unique_ptr<dds::RawReader> reader;
    std::uint32_t id = 0;
  };
  HttpReply Http(const HttpRequest& request);
  HttpReply Control(const std::string& query);
  // Takes what arrived: raw samples to their channels, typed ones into the view.
  void Poll();

  dds::NodeContext& ctx_;
  config::Web settings_;
  std::vector<RawChannel> raw_;
  std::uint32_t scene_channel_ = 0;
  dds::Reader<wire::Pose> poses_;
  dds::Reader<wire::Frame> frames_;
  dds::Reader<wire::EpisodeControl> episodes_;
  dds::Reader<wire::EpisodeStats> stats_;
  dds::Reader<wire::EpisodeRecord> records_;
  dds::EStopWatch estop_;
  std::mutex mutex_;  // view_, op_, last_message_: the DDS loop and the server's thread
  RunView view_;
  std::optional<teleop::Operator> op_;
  std::optional<teleop::OperatorBus> bus_;
  std::string last_message_;
  std::unique_ptr<FoxgloveServer> server_;  // last: it calls Http() until destroyed
};

}  // namespace brids::web
