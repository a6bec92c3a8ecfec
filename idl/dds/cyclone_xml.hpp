// The Cyclone DDS configuration of a node, generated from the deployment config
// (runtime.proto `Runtime.network`), never hand-kept. Passed to dds_create_domain, so it
// wins over any CYCLONEDDS_URI in the environment.
//
//  LOOPBACK (default): interface 127.0.0.1, multicast off, unicast peer 127.0.0.1,
//    ParticipantIndex auto with MaxAutoParticipantIndex = max_participants - 1.
//  MULTI_MACHINE: interface by name or address (or Cyclone's choice), the listed unicast
//    peers (plus multicast if enabled), the same participant index rules.
//  Both: Discovery/LeaseDuration = lease_duration_s.
#pragma once

#include <string>

#include "idl/config/brids_config.pb.h"

namespace brids::dds {

// Returns the <CycloneDDS> XML document for 'network'. Throws std::invalid_argument naming
// the field for values that would make invalid XML (e.g. '<' in an address).
std::string CycloneXml(const config::Network& network);

}  // namespace brids::dds
