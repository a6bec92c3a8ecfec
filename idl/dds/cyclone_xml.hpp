// The Cyclone DDS configuration of a node, generated from the deployment config
// (runtime.proto `Runtime.network`), never hand-kept. Passed to dds_create_domain, so it
// wins over any CYCLONEDDS_URI in the environment.
//
//  LOOPBACK (default): interface 127.0.0.1, multicast off, unicast peer 127.0.0.1,
//    ParticipantIndex auto with MaxAutoParticipantIndex = max_participants - 1 (the Config
//    overload: the deployment's size, below).
//  MULTI_MACHINE: interface by name or address (or Cyclone's choice), the listed unicast
//    peers (plus multicast if enabled), the same participant index rules.
//  Both: Discovery/LeaseDuration = lease_duration_s.
//  Sized by the deployment (the Config overload, which the node runtime uses): at least
//    ParticipantsFor(config) participants per machine, and Cyclone's DomainGain (ports per
//    domain id, 250 by default) grown when their ports would run into the next domain's.
//  With runtime.network.shared_memory: Domain/SharedMemory enabled (iceoryx; see
//    shared_memory.hpp for what goes over it and what it needs).
//  With security (config `security`, deploy/security/make_certs.sh): the builtin DDS Security
//    plugins with this node's identity; an unauthenticated participant then matches nothing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "idl/config/brids_config.pb.h"
#include "idl/config/config_loader.hpp"

namespace brids::dds {

// The files of one node's DDS Security identity and of the deployment's policy.
struct SecurityFiles {
  std::filesystem::path identity_ca;  // ca.cert.pem (also the permissions CA)
  std::filesystem::path certificate;  // identities/<node>.cert.pem
  std::filesystem::path private_key;  // identities/<node>.key.pem
  std::filesystem::path governance;   // governance.p7s
  std::filesystem::path permissions;  // permissions.p7s
};

// The security files of node 'node_name' when loaded.config().security().enabled(), else
// nullopt. Throws config::ConfigError naming the setting and the missing file.
std::optional<SecurityFiles> SecurityFilesFor(const config::LoadedConfig& loaded,
                                              std::string_view node_name);

// Returns the <CycloneDDS> XML document for 'network' (and 'security' when given). Throws
// std::invalid_argument naming the field for values that would make invalid XML (e.g. '<' in
// an address). 'batch_writes' (Internal/WriteBatch, for the whole process): a write is queued
// until Writer::Flush, so what a node writes together leaves as one packet per reader.
std::string CycloneXml(const config::Network& network,
                       const std::optional<SecurityFiles>& security = std::nullopt,
                       bool batch_writes = false);

// The receive buffer every Cyclone socket asks for (Internal/SocketReceiveBufferSize max; the
// kernel grants at most net.core.rmem_max, silently: min stays Cyclone's default, so a machine
// with less still starts). Cyclone's default, 1 MiB, overflowed at the end of a 100-learner
// episode: 100 Q-tables of 60 KB reach the coordinator at once, 1552-3417 datagrams were
// dropped (/proc/net/snmp RcvbufErrors) and repaired on the writers' 100 ms heartbeat, and the
// merge took 80-110 ms; with 4 MiB none dropped and it took 9-26 ms (tests/bench/README.md
// "2026-12-24: the coordinator's receive buffer").
inline constexpr std::string_view kSocketReceiveBuffer = "4MiB";

// Participants besides the learners a deployment may have on one machine: the simulator,
// coordinator, bridge, tracker, perception, viewer, recorder, teleop, formation, replay, the
// launcher's probe, observers and tests' participants, and spares for restarts.
inline constexpr std::uint32_t kParticipantsBesideLearners =
    config::kParticipantsPerMachineBesideLearners;
// The participants one machine must be able to hold for 'config': episode.agents +
// kParticipantsBesideLearners + runtime.observers (every learner may run on one machine:
// loopback, or one host of many); MULTI_MACHINE with runtime.network.learners_per_machine set:
// that many learners instead of episode.agents (a machine that runs more cannot create them:
// Cyclone finds no free participant index). Without runtime.network.max_participants set, that is
// also MaxAutoParticipantIndex + 1: unicast discovery sends every SPDP message to each index of
// every peer, so unused indices cost packets and wake-ups every lease period.
// (config::ParticipantsPerMachine: the one rule, which the config loader checks at load.)
inline std::uint32_t ParticipantsFor(const config::Config& config) {
  return config::ParticipantsPerMachine(config);
}

// Cyclone's port mapping (Discovery/Ports): a participant with index i of domain d uses the
// unicast ports base + gain * d + 10 + 2 i (discovery) and + 11 + 2 i (data).
struct PortPlan {
  std::uint32_t max_participant_index = 0;
  std::uint32_t domain_gain = 250;  // Cyclone's default; grown only when needed
  std::uint32_t highest_port = 0;   // of domain 'domain_id', for the highest index
};
inline constexpr std::uint32_t kPortBase = 7400;
// The ports of 'participants' in 'domain_id', with room for 'headroom' participants
// (runtime.network.max_participants) as far as ports go below 65536. Throws
// config::ConfigError naming runtime.domain_id and the count when 'participants' do not fit.
PortPlan PlanPorts(std::uint32_t participants, std::uint32_t domain_id, std::uint32_t headroom = 0);

// The XML for a node of 'config' in 'domain_id': runtime.network, sized by ParticipantsFor
// and max_participants (MaxAutoParticipantIndex, and Ports/DomainGain when the default 250
// does not fit).
// 'index': which participant index the process takes. kLowestFree (every node): Cyclone's
// "auto". kHighest: the highest one the peers' unicast discovery reaches, for a measuring
// observer that should be served last. Cyclone sends a sample to its readers in port order,
// i.e. index order on one host (deploy/launcher/supervisor.hpp "Start order"); indices are
// handed out lowest first, so that one is free unless the machine is full. Cyclone 0.10 sends
// SPDP to the indices 0 .. MaxAutoParticipantIndex - 1 of a peer only (a node's sendmsg
// destinations under strace: 18 ports for MaxAutoParticipantIndex 18): a participant at
// MaxAutoParticipantIndex itself is found only when its own periodic SPDP reaches the others,
// seconds late (the bench's observer there missed episode 1 and, at 30 agents, every merged
// table). So kHighest is MaxAutoParticipantIndex - 1.
enum class ParticipantIndex { kLowestFree, kHighest };
std::string CycloneXml(const config::Config& config, std::uint32_t domain_id,
                       const std::optional<SecurityFiles>& security = std::nullopt,
                       bool batch_writes = false,
                       ParticipantIndex index = ParticipantIndex::kLowestFree);

}  // namespace brids::dds
