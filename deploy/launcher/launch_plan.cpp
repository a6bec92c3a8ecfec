#include "deploy/launcher/launch_plan.hpp"

#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "agents/node/agent_ids.hpp"
#include "idl/dds/node_runtime.hpp"

namespace brids::launcher {
namespace {

// The nodes that write or read the lockstep frame's chain (poses and frame out, actions back),
// and those that only watch it (supervisor.hpp "Start order").
const std::set<std::string> kFramePath{"simulator", "agent",  "tracker",  "bridge",
                                       "replay",    "teleop", "formation"};
const std::set<std::string> kOffFramePath{"coordinator", "viewer", "web", "recorder"};

std::vector<std::string> SplitSelectors(const std::vector<std::string>& only) {
  std::vector<std::string> out;
  for (const auto& item : only) {
    std::stringstream stream(item);
    std::string token;
    while (std::getline(stream, token, ',')) {
      if (!token.empty()) out.push_back(token);
    }
  }
  return out;
}

bool Selected(const std::vector<std::string>& selectors, const std::string& kind,
              const std::string& label, std::set<std::string>& used) {
  if (selectors.empty()) return true;
  bool hit = false;
  for (const auto& s : selectors) {
    if (s == kind || s == label) {
      used.insert(s);
      hit = true;
    }
  }
  return hit;
}

// 'arg' with every "{id}" replaced by 'id'.
std::string WithId(std::string arg, std::uint32_t id) {
  const std::string key = "{id}";
  const std::string value = std::to_string(id);
  for (auto at = arg.find(key); at != std::string::npos; at = arg.find(key, at + value.size())) {
    arg.replace(at, key.size(), value);
  }
  return arg;
}

// The processes of launch entry 'n': each one's ids (one id a process; an agent_ids entry:
// one process hosting them all). Checks agent_ids; throws PlanError.
std::vector<std::vector<std::int32_t>> ProcessesOf(const config::Config& config, int n) {
  const auto& node = config.runtime().launch().node(n);
  const bool agent = node.kind() == "agent";
  const std::string where = "runtime.launch.node[" + std::to_string(n) + "]";
  if (!node.has_agent_ids()) {
    std::uint32_t count = node.count();
    if (count == 0) count = agent ? config.episode().agents() : 1;
    std::vector<std::vector<std::int32_t>> out;
    for (std::uint32_t i = 0; i < count; ++i) {
      out.push_back({static_cast<std::int32_t>(node.first_id() + i)});
    }
    return out;
  }
  if (!agent) {
    throw PlanError(where + ": agent_ids is for kind \"agent\" only, not \"" + node.kind() + "\".");
  }
  if (node.count() > 1 || node.has_first_id()) {
    throw PlanError(where +
                    ": agent_ids names the learners of one process; leave count and first_id "
                    "unset.");
  }
  std::vector<std::int32_t> ids;
  try {
    ids = agents::ParseAgentIds(node.agent_ids());
  } catch (const std::invalid_argument& e) {
    throw PlanError(where + " agent_ids " + e.what());
  }
  const auto agents = static_cast<std::int32_t>(config.episode().agents());
  if (ids.back() > agents) {
    throw PlanError(where + " agent_ids \"" + node.agent_ids() + "\": agent " +
                    std::to_string(ids.back()) + " is not in this deployment (agents 1.." +
                    std::to_string(agents) + ").");
  }
  return {ids};
}

}  // namespace

std::vector<ChildSpec> BuildPlan(const config::Config& config, const PlanInputs& inputs) {
  const auto selectors = SplitSelectors(inputs.only);
  std::set<std::string> used;
  std::vector<ChildSpec> plan;
  std::set<std::string> labels;
  std::map<std::int32_t, std::string> agent_process;  // learner id -> the label hosting it
  const auto& launch = config.runtime().launch();
  for (int n = 0; n < launch.node_size(); ++n) {
    const auto& node = launch.node(n);
    const bool agent = node.kind() == "agent";
    const auto processes = ProcessesOf(config, n);
    for (const auto& ids : processes) {
      const auto id = static_cast<std::uint32_t>(ids.front());
      std::string label = node.kind();
      if (node.has_agent_ids()) {
        label += ":" + agents::AgentIdsLabel(ids);
      } else if (agent || processes.size() > 1 || node.has_first_id()) {
        label += ":" + std::to_string(id);
      }
      if (!labels.insert(label).second) {
        throw PlanError("runtime.launch.node[" + std::to_string(n) + "]: duplicate node " + label);
      }
      for (const std::int32_t a : agent ? ids : std::vector<std::int32_t>{}) {
        if (const auto [it, fresh] = agent_process.emplace(a, label); !fresh) {
          throw PlanError("runtime.launch.node[" + std::to_string(n) + "]: agent " +
                          std::to_string(a) + " of " + label + " is hosted by " + it->second +
                          " already.");
        }
      }
      if (!Selected(selectors, node.kind(), label, used)) continue;
      ChildSpec child;
      child.label = label;
      if (node.has_program()) {
        child.argv.push_back(node.program());
      } else {
        child.argv.push_back((inputs.bin_dir / ("brids_" + node.kind())).string());
        child.argv.push_back("--config");
        child.argv.push_back(std::filesystem::absolute(inputs.config_file).string());
        for (const auto& o : inputs.overrides) {
          child.argv.push_back("--set");
          child.argv.push_back(o);
        }
        std::string name = label;
        for (auto& c : name) {
          if (c == ':') c = '-';
        }
        child.argv.push_back("--node-name");
        child.argv.push_back(name);
        if (node.has_agent_ids()) {
          child.argv.push_back("--agent-ids");
          child.argv.push_back(node.agent_ids());
        } else if (agent) {
          child.argv.push_back("--agent-id");
          child.argv.push_back(std::to_string(id));
        }
      }
      for (const auto& a : node.args()) child.argv.push_back(WithId(a, id));
      child.restart = node.restart();
      child.essential = node.essential();
      child.exit_ends_run = node.exit_ends_run();
      if (agent) child.needed_group = "agent";
      if (!node.has_program()) {
        if (kFramePath.count(node.kind()) > 0) child.up_line = std::string(dds::kNodeUpLine);
        child.after_frame_path = kOffFramePath.count(node.kind()) > 0;
      }
      plan.push_back(std::move(child));
    }
  }
  for (const auto& s : selectors) {
    if (used.count(s) == 0) {
      throw PlanError("--only " + s +
                      ": no such node in runtime.launch (labels look like "
                      "\"agent:2\", \"simulator\")");
    }
  }
  if (plan.empty()) throw PlanError("runtime.launch: nothing to start");
  return plan;
}

}  // namespace brids::launcher
