// The coordinator node's log and error lines that say more than one fact, each a whole sentence
// built here (the node only passes the facts). A plain library: no DDS, no clock.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace brids::coordinator::lines {

// "agent 2", "agents 1 and 3", "agents 1, 2 and the simulator", "the simulator": 'ids' and
// then 'nodes', the last two joined by "and".
std::string MissingList(const std::vector<std::uint32_t>& ids,
                        const std::vector<std::string>& nodes);
// One decimal: "2.0".
std::string Seconds1(double s);
// A publication handle as "0x1a2b".
std::string Hex(std::uint64_t handle);

// At start: the deployment was not up within runtime.start_timeout_s (an error; exit 1).
std::string DeploymentMissing(double timeout_s, const std::vector<std::uint32_t>& agents,
                              const std::vector<std::string>& nodes);
// LOCKSTEP: a writer of the episode's frames or truth lost liveliness before its final frame.
// 'node' is "simulator" or "tracker", 'writer' "frame" or "truth".
std::string FrameSourceLost(std::uint32_t episode, const std::string& node,
                            const std::string& writer, std::uint32_t last_frame);
// No simulator came back within runtime.start_timeout_s (an error; exit 1).
std::string SimulatorNotBack(std::uint32_t episode, double timeout_s, const std::string& topic);
// The frame writer is alive but published no new frame for runtime.frame_stall_timeout_s.
// 'writers' as the node names them ("writer (the simulator or tracker, publication 0x1a2b)").
std::string Stalled(std::uint32_t episode, const std::string& topic, double timeout_s,
                    std::optional<std::uint32_t> newest, const std::string& writers);
// Stalled before its first frame right after a stalled episode (an error; exit 1).
std::string FramesGone(std::uint32_t episode, const std::string& topic, double timeout_s,
                       const std::string& writers);
// The collection deadline passed with contributions missing.
std::string CollectTimedOut(std::uint32_t episode, double timeout_s);
// One absent agent of a recorded episode, with its reason.
std::string RecordedWithout(std::uint32_t episode, std::uint32_t agent, const std::string& reason);
// A sample of agent 'agent' from a writer that is not its own ('count': such writers so far).
std::string ForeignWriter(const std::string& what, std::int32_t agent, std::uint64_t publication,
                          std::size_t count);

}  // namespace brids::coordinator::lines
