#include "idl/dds/cyclone_xml.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "idl/dds/shared_memory.hpp"

namespace brids::dds {
namespace {

// Rejects characters that would need escaping: addresses, names and paths never contain them.
const std::string& Plain(const std::string& value, const std::string& field) {
  if (value.find_first_of("<>&\"'") != std::string::npos) {
    throw std::invalid_argument(field + ": invalid character in '" + value + "'");
  }
  return value;
}

bool LooksLikeAddress(const std::string& value) {
  return !value.empty() &&
         value.find_first_not_of("0123456789.:abcdefABCDEF") == std::string::npos &&
         (value.find('.') != std::string::npos || value.find(':') != std::string::npos);
}

std::string FileUri(const std::filesystem::path& path) {
  return "file:" + Plain(std::filesystem::absolute(path).string(), "security.dir");
}

void AppendSecurity(std::ostringstream& xml, const SecurityFiles& f) {
  xml << "<Security><Authentication>"
      << "<IdentityCA>" << FileUri(f.identity_ca) << "</IdentityCA>"
      << "<IdentityCertificate>" << FileUri(f.certificate) << "</IdentityCertificate>"
      << "<PrivateKey>" << FileUri(f.private_key) << "</PrivateKey>"
      << "</Authentication><AccessControl>"
      << "<PermissionsCA>" << FileUri(f.identity_ca) << "</PermissionsCA>"
      << "<Governance>" << FileUri(f.governance) << "</Governance>"
      << "<Permissions>" << FileUri(f.permissions) << "</Permissions>"
      << "</AccessControl></Security>";
}

}  // namespace

std::optional<SecurityFiles> SecurityFilesFor(const config::LoadedConfig& loaded,
                                              std::string_view node_name) {
  const auto& security = loaded.config.security();
  if (!security.enabled()) return std::nullopt;
  if (security.dir().empty()) {
    throw config::ConfigError(
        "security.dir: empty while security.enabled is true (make the files with "
        "deploy/security/make_certs.sh and name its --out directory)");
  }
  const std::filesystem::path dir = loaded.Resolve(security.dir());
  const std::string node(node_name);
  SecurityFiles files{dir / "ca.cert.pem", dir / "identities" / (node + ".cert.pem"),
                      dir / "identities" / (node + ".key.pem"), dir / "governance.p7s",
                      dir / "permissions.p7s"};
  for (const auto* path : {&files.identity_ca, &files.certificate, &files.private_key,
                           &files.governance, &files.permissions}) {
    if (!std::filesystem::is_regular_file(*path)) {
      throw config::ConfigError("security.dir: " + path->string() + " does not exist (node '" +
                                node + "' has no identity there? see deploy/security/README.md)");
    }
  }
  return files;
}

namespace {
std::string Xml(const config::Network& network, const std::optional<SecurityFiles>& security,
                bool batch_writes, std::uint32_t domain_gain,
                ParticipantIndex index = ParticipantIndex::kLowestFree);
}  // namespace

std::string CycloneXml(const config::Network& network, const std::optional<SecurityFiles>& security,
                       bool batch_writes) {
  return Xml(network, security, batch_writes, PortPlan{}.domain_gain);
}

PortPlan PlanPorts(std::uint32_t participants, std::uint32_t domain_id, std::uint32_t headroom) {
  PortPlan plan;
  const std::uint32_t need = std::max<std::uint32_t>(participants, 1);
  const std::uint32_t want = std::max(need, headroom);
  // Offsets 10 + 2i and 11 + 2i of every index must stay below the next domain's base. Only
  // the participants needed grow the gain (every node of the deployment derives the same one;
  // a tool with Cyclone's default still finds a deployment of up to 119 participants).
  const std::uint64_t span = 12 + 2ull * (need - 1);
  if (span > plan.domain_gain) plan.domain_gain = static_cast<std::uint32_t>(span);
  const std::uint64_t base = kPortBase + std::uint64_t{plan.domain_gain} * domain_id;
  const std::uint64_t needed = base + 11 + 2ull * (need - 1);
  if (needed > 65535) {
    throw config::ConfigError(
        "runtime.domain_id " + std::to_string(domain_id) + " with " + std::to_string(need) +
        " participants per machine (episode.agents + " +
        std::to_string(kParticipantsBesideLearners) + " + runtime.observers) needs UDP port " +
        std::to_string(needed) +
        " (> 65535): use a smaller domain id or fewer participants per machine");
  }
  // The headroom (runtime.network.max_participants) only as far as the domain's ports go.
  const std::uint64_t fits =
      std::min<std::uint64_t>((65535 - base - 11) / 2, (plan.domain_gain - 12) / 2) + 1;
  plan.max_participant_index = static_cast<std::uint32_t>(std::min<std::uint64_t>(want, fits)) - 1;
  plan.highest_port = static_cast<std::uint32_t>(base + 11 + 2ull * plan.max_participant_index);
  return plan;
}

std::string CycloneXml(const config::Config& config, std::uint32_t domain_id,
                       const std::optional<SecurityFiles>& security, bool batch_writes,
                       ParticipantIndex index) {
  config::Network network = config.runtime().network();
  // Unicast discovery sends every SPDP message to each index 0..MaxAutoParticipantIndex - 1 of every
  // peer, whether a participant has it or not: at 30 agents and Cyclone's 100 indices that was
  // ~130 packets per participant every lease period, 4 800 wake-ups a second across the nodes
  // (tests/bench/README.md). Indices are handed out lowest first, so a deployment's own nodes
  // stay below ParticipantsFor; max_participants, when set, is headroom beyond that.
  const std::uint32_t headroom = network.has_max_participants() ? network.max_participants() : 0;
  const PortPlan plan = PlanPorts(ParticipantsFor(config), domain_id, headroom);
  network.set_max_participants(plan.max_participant_index + 1);
  return Xml(network, security, batch_writes, plan.domain_gain, index);
}

namespace {
std::string Xml(const config::Network& network, const std::optional<SecurityFiles>& security,
                bool batch_writes, std::uint32_t domain_gain, ParticipantIndex index) {
  const bool loopback = network.profile() == config::Network::LOOPBACK;
  std::ostringstream xml;
  xml << "<CycloneDDS><Domain Id=\"any\"><General><Interfaces>";
  if (loopback) {
    xml << "<NetworkInterface address=\"127.0.0.1\"/>";
  } else if (!network.interface().empty()) {
    const std::string& itf = Plain(network.interface(), "runtime.network.interface");
    xml << "<NetworkInterface " << (LooksLikeAddress(itf) ? "address" : "name") << "=\"" << itf
        << "\"/>";
  } else {
    xml << "<NetworkInterface autodetermine=\"true\"/>";
  }
  xml << "</Interfaces><AllowMulticast>"
      << ((!loopback && network.multicast()) ? "default" : "false") << "</AllowMulticast>";
  if (loopback) {
    // lo's MTU is 64 KiB: a 640x9 Q-table (46 KB) goes out as one datagram per reader instead
    // of 35 fragments of 1344 B packed into four 14.7 KB messages (Cyclone's defaults, sized
    // for Ethernet).
    xml << "<MaxMessageSize>65500B</MaxMessageSize><FragmentSize>65000B</FragmentSize>";
  }
  xml << "</General><Discovery><ParticipantIndex>"
      << (index == ParticipantIndex::kHighest
              ? std::to_string(std::max<std::uint32_t>(network.max_participants(), 2) - 2)
              : std::string("auto"))
      << "</ParticipantIndex>"
      << "<MaxAutoParticipantIndex>" << (network.max_participants() - 1)
      << "</MaxAutoParticipantIndex>";
  if (domain_gain != PortPlan{}.domain_gain) {
    xml << "<Ports><DomainGain>" << domain_gain << "</DomainGain></Ports>";
  }
  xml << "<Peers>";
  if (loopback) {
    xml << "<Peer address=\"127.0.0.1\"/>";
  } else {
    for (int i = 0; i < network.peers_size(); ++i) {
      xml << "<Peer address=\""
          << Plain(network.peers(i), "runtime.network.peers[" + std::to_string(i) + "]") << "\"/>";
    }
  }
  const auto lease_ms = static_cast<long long>(std::llround(network.lease_duration_s() * 1000.0));
  xml << "</Peers><LeaseDuration>" << lease_ms << "ms</LeaseDuration></Discovery>";
  xml << "<Internal>" << (batch_writes ? "<WriteBatch>true</WriteBatch>" : "")
      << "<SocketReceiveBufferSize max=\"" << kSocketReceiveBuffer << "\"/></Internal>";
  if (network.shared_memory()) {
    // Cyclone 0.10's iceoryx (idl/dds/shared_memory.hpp): the default service name
    // (Prefix DDS_CYCLONE) and locator (the interface's MAC: all zeros on lo, so every process
    // of a loopback deployment is one iceoryx host); iceoryx logs warnings and errors only.
    xml << "<SharedMemory><Enable>true</Enable><LogLevel>" << kIceoryxLogLevel
        << "</LogLevel></SharedMemory>";
  }
  if (security) AppendSecurity(xml, *security);
  xml << "</Domain></CycloneDDS>";
  return xml.str();
}
}  // namespace

}  // namespace brids::dds
