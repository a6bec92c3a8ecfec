#include "agents/node/agent_host.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "agents/node/agent_ids.hpp"
#include "agents/node/partial_sum_wire.hpp"
#include "agents/node/policy_file.hpp"

namespace brids::agents {

using namespace std::chrono_literals;

void AgentHost::AddFlags(CLI::App& app, Flags& f) {
  auto* one = app.add_option("--agent-id", f.agent_id, "this learner's id (1..episode.agents)");
  app.add_option("--agent-ids", f.agent_ids,
                 "host several learners in this process, each its own DDS participant: ids "
                 "and ranges, e.g. 1-50 or 1,3,5-7")
      ->excludes(one);
  app.add_option("--policy", f.policy,
                 "evaluation mode: act greedily on this saved table (overrides "
                 "learning.evaluation.policy_file; {agent} becomes the learner's id)");
}

namespace {

// The ids the flags name, each checked against the deployment: the error sentences of the
// agent's command line, built here.
std::vector<std::int32_t> IdsOf(const dds::NodeContext& ctx, const AgentHost::Flags& flags) {
  const std::string file = ctx.loaded_config().file.string();
  const auto agents = static_cast<std::int32_t>(ctx.config().episode().agents());
  std::vector<std::int32_t> ids;
  std::string flag;
  if (!flags.agent_ids.empty()) {
    flag = "--agent-ids " + flags.agent_ids;
    try {
      ids = ParseAgentIds(flags.agent_ids);
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError("--agent-ids " + std::string(e.what()));
    }
  } else if (flags.agent_id != 0) {
    flag = "--agent-id " + std::to_string(flags.agent_id);
    ids = {flags.agent_id};
  } else {
    throw config::ConfigError(
        "brids_agent needs --agent-id N (one learner) or --agent-ids LIST (several).");
  }
  for (const std::int32_t id : ids) {
    if (id < 1 || id > agents) {
      const std::string which = ids.size() > 1 ? ": agent " + std::to_string(id) : "";
      throw config::ConfigError(file + ": " + flag + which +
                                " is not in this deployment (agents 1.." + std::to_string(agents) +
                                ").");
    }
  }
  if (ids.size() > 1 && ctx.config().security().enabled()) {
    throw config::ConfigError(
        file + ": " + flag +
        ": with security.enabled every learner needs its own DDS Security identity, which "
        "one process cannot hold for several participants; run one learner per process "
        "(--agent-id).");
  }
  return ids;
}

}  // namespace

AgentHost::AgentHost(dds::NodeContext& ctx, const Flags& flags) : ctx_(ctx) {
  const std::vector<std::int32_t> ids = IdsOf(ctx, flags);
  const auto policy = [&](std::int32_t id) {
    return flags.policy.empty() ? std::string() : PolicyPathFor(flags.policy, id);
  };
  actions_ = std::make_unique<ActionBatch>(ctx, ids);  // with one learner: on its participant
  if (ids.size() == 1 && flags.agent_ids.empty()) {
    ctx.set_writer_label(dds::AgentLabel(ids.front()));  // the coordinator counts only these
    learners_.push_back(
        std::make_unique<AgentNode>(ctx, ids.front(), policy(ids.front()), *actions_));
    return;
  }
  for (const std::int32_t id : ids) {
    const std::string name = "agent-" + std::to_string(id);
    contexts_.push_back(std::make_unique<dds::NodeContext>(ctx, name, ctx.log().clone(name)));
    contexts_.back()->set_writer_label(dds::AgentLabel(id));  // each learner's own label
    learners_.push_back(std::make_unique<AgentNode>(*contexts_.back(), id, policy(id), *actions_));
  }
  ctx_.log().info(
      "hosting {} learners ({}), each its own participant; their actions on one writer ({})",
      ids.size(), AgentIdsLabel(ids), dds::AgentsLabel(ids));
  ids_ = ids;
  running_ = {ids.begin(), ids.end()};
  const auto& sharing = ctx.config().sharing();
  if (sharing.partial_sums()) partial_kind_ = PartialKindOf(sharing.strategy());
  if (!partial_kind_) return;
  std::vector<std::uint32_t> all(ids.begin(), ids.end());
  std::sort(all.begin(), all.end());
  const std::string label = PartialSumLabel(all);
  partial_writers_.emplace(label, ctx_.MakeWriter(dds::kPartialQTableTopic, 0, label));
  control_.emplace(ctx_.MakeReader(dds::kEpisodeTopic));
  for (auto& learner : learners_) {
    learner->SetTableSink([this](std::int32_t id, std::uint32_t episode, const QTable& table) {
      Deliver(id, episode, table);
    });
  }
  ctx_.log().info(
      "sharing.partial_sums: one partial sum of these {} learners' tables per episode "
      "on {}",
      ids.size(), dds::kPartialQTableTopic.name);
}

void AgentHost::TakeStarts() {
  if (!control_) return;
  for (const auto& s : control_->Take()) {
    if (!s.info.valid || s.data.phase != wire::EpisodePhase::kStart) continue;
    std::set<std::int32_t> ours;
    for (const std::int32_t id : ids_) {
      const auto& listed = s.data.agent_ids;  // empty: every agent
      if (listed.empty() || std::find(listed.begin(), listed.end(), id) != listed.end())
        ours.insert(id);
    }
    std::lock_guard lock(mutex_);
    taking_part_[s.data.episode] = std::move(ours);
    PublishComplete();
  }
}

void AgentHost::Deliver(std::int32_t id, std::uint32_t episode, const QTable& table) {
  std::lock_guard lock(mutex_);
  pending_[episode].insert_or_assign(id, table);
  PublishComplete();
}

void AgentHost::PublishComplete() {
  for (auto it = pending_.begin(); it != pending_.end();) {
    const std::uint32_t episode = it->first;
    const auto start = taking_part_.find(episode);
    bool complete = start != taking_part_.end() && episode > published_;
    if (complete) {
      for (const std::int32_t id : start->second) {
        complete &= it->second.count(id) != 0 || running_.count(id) == 0;
      }
    }
    if (!complete) {
      ++it;
      continue;
    }
    std::vector<std::pair<std::uint32_t, const QTable*>> sources;
    for (const auto& [id, table] : it->second) {
      if (start->second.count(id) != 0)
        sources.emplace_back(static_cast<std::uint32_t>(id), &table);
    }
    if (!sources.empty()) {
      const PartialSum sum = SumOf(*partial_kind_, episode, sources);
      const std::string label = PartialSumLabel(sum.source_ids);
      auto writer = partial_writers_.find(label);
      if (writer == partial_writers_.end()) {
        writer =
            partial_writers_.emplace(label, ctx_.MakeWriter(dds::kPartialQTableTopic, 0, label))
                .first;
      }
      writer->second.Write(ToWire(sum, ctx_.config().sharing().strategy()));
      ctx_.log().debug("episode {}: partial sum of {} learners written", episode, sources.size());
    }
    published_ = episode;
    it = pending_.erase(pending_.begin(), std::next(it));  // older ones never complete now
  }
}

AgentHost::~AgentHost() {
  learners_.clear();  // before their contexts and the action writer
}

int AgentHost::Run() {
  if (contexts_.empty()) return learners_.front()->Run();
  std::vector<int> status(learners_.size(), 0);
  std::atomic<std::size_t> running{learners_.size()};
  std::vector<std::thread> threads;
  threads.reserve(learners_.size());
  for (std::size_t i = 0; i < learners_.size(); ++i) {
    threads.emplace_back([&, i] {
      try {
        status[i] = learners_[i]->Run();
      } catch (const std::exception& e) {
        contexts_[i]->log().error("This learner stopped on an error: {}.", e.what());
        status[i] = 1;
      }
      if (partial_kind_) {  // it no longer holds back a partial sum
        std::lock_guard lock(mutex_);
        running_.erase(ids_[i]);
        PublishComplete();
      }
      running.fetch_sub(1);
    });
  }
  // The signals reach this context only; a learner that stops alone does not stop the rest.
  dds::WaitSet waitset = ctx_.MakeWaitSet();
  if (control_) waitset.AttachData(*control_);
  while (!ctx_.StopRequested() && running.load() > 0) {
    waitset.Wait(dds::In(200ms));
    TakeStarts();
    actions_->Flush();  // the bound on an action queued for a frame a learner never answers
  }
  for (auto& c : contexts_) c->RequestStop();
  for (auto& t : threads) t.join();
  for (const int s : status) {
    if (s != 0) return s;
  }
  return 0;
}

}  // namespace brids::agents
