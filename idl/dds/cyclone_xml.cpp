#include "idl/dds/cyclone_xml.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace brids::dds {
namespace {

// Rejects characters that would need escaping: addresses and names never contain them.
const std::string& Plain(const std::string& value, const std::string& field) {
  if (value.find_first_of("<>&\"'") != std::string::npos) {
    throw std::invalid_argument("runtime.network." + field + ": invalid character in '" + value +
                                "'");
  }
  return value;
}

bool LooksLikeAddress(const std::string& value) {
  return !value.empty() &&
         value.find_first_not_of("0123456789.:abcdefABCDEF") == std::string::npos &&
         (value.find('.') != std::string::npos || value.find(':') != std::string::npos);
}

}  // namespace

std::string CycloneXml(const config::Network& network) {
  const bool loopback = network.profile() == config::Network::LOOPBACK;
  std::ostringstream xml;
  xml << "<CycloneDDS><Domain Id=\"any\"><General><Interfaces>";
  if (loopback) {
    xml << "<NetworkInterface address=\"127.0.0.1\"/>";
  } else if (!network.interface().empty()) {
    const std::string& itf = Plain(network.interface(), "interface");
    xml << "<NetworkInterface " << (LooksLikeAddress(itf) ? "address" : "name") << "=\"" << itf
        << "\"/>";
  } else {
    xml << "<NetworkInterface autodetermine=\"true\"/>";
  }
  xml << "</Interfaces><AllowMulticast>"
      << ((!loopback && network.multicast()) ? "default" : "false") << "</AllowMulticast>"
      << "</General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
      << "<MaxAutoParticipantIndex>" << (network.max_participants() - 1)
      << "</MaxAutoParticipantIndex><Peers>";
  if (loopback) {
    xml << "<Peer address=\"127.0.0.1\"/>";
  } else {
    for (int i = 0; i < network.peers_size(); ++i) {
      xml << "<Peer address=\"" << Plain(network.peers(i), "peers[" + std::to_string(i) + "]")
          << "\"/>";
    }
  }
  const auto lease_ms = static_cast<long long>(std::llround(network.lease_duration_s() * 1000.0));
  xml << "</Peers><LeaseDuration>" << lease_ms << "ms</LeaseDuration></Discovery>"
      << "</Domain></CycloneDDS>";
  return xml.str();
}

}  // namespace brids::dds
