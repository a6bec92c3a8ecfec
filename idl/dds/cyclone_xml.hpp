// The Cyclone DDS configuration of a node, generated from the deployment config
// (runtime.proto `Runtime.network`), never hand-kept. Passed to dds_create_domain, so it
// wins over any CYCLONEDDS_URI in the environment.
//
//  LOOPBACK (default): interface 127.0.0.1, multicast off, unicast peer 127.0.0.1,
//    ParticipantIndex auto with MaxAutoParticipantIndex = max_participants - 1.
//  MULTI_MACHINE: interface by name or address (or Cyclone's choice), the listed unicast
//    peers (plus multicast if enabled), the same participant index rules.
//  Both: Discovery/LeaseDuration = lease_duration_s.
//  With security (config `security`, deploy/security/make_certs.sh): the builtin DDS Security
//    plugins with this node's identity; an unauthenticated participant then matches nothing.
#pragma once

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

}  // namespace brids::dds
