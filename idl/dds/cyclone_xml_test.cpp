#include "idl/dds/cyclone_xml.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "idl/dds/entities.hpp"

namespace brids::dds {
namespace {

bool Has(const std::string& xml, const std::string& part) {
  return xml.find(part) != std::string::npos;
}

TEST(CycloneXml, LoopbackIsLoopbackOnlyUnicastWithManyParticipants) {
  config::Network network;  // defaults: LOOPBACK
  const std::string xml = CycloneXml(network);
  EXPECT_TRUE(Has(xml, "<NetworkInterface address=\"127.0.0.1\"/>")) << xml;
  EXPECT_TRUE(Has(xml, "<AllowMulticast>false</AllowMulticast>")) << xml;
  EXPECT_TRUE(Has(xml, "<Peer address=\"127.0.0.1\"/>")) << xml;
  EXPECT_TRUE(Has(xml, "<ParticipantIndex>auto</ParticipantIndex>")) << xml;
  EXPECT_TRUE(
      Has(xml, "<MaxAutoParticipantIndex>" + std::to_string(network.max_participants() - 1) + "<"))
      << xml;
  EXPECT_GE(network.max_participants(), 30u);
  EXPECT_TRUE(Has(xml, "<LeaseDuration>2000ms</LeaseDuration>")) << xml;
  EXPECT_TRUE(Has(xml, "<MaxMessageSize>65500B</MaxMessageSize>")) << xml;
}

TEST(CycloneXml, LoopbackIgnoresMultiMachineFields) {
  config::Network network;
  network.set_interface("eth0");
  network.add_peers("10.0.0.2");
  network.set_multicast(true);
  const std::string xml = CycloneXml(network);
  EXPECT_FALSE(Has(xml, "eth0"));
  EXPECT_FALSE(Has(xml, "10.0.0.2"));
  EXPECT_TRUE(Has(xml, "<AllowMulticast>false</AllowMulticast>"));
}

TEST(CycloneXml, MultiMachineUsesInterfaceAndPeers) {
  config::Network network;
  network.set_profile(config::Network::MULTI_MACHINE);
  network.set_interface("eth1");
  network.add_peers("192.168.1.10");
  network.add_peers("robot-host");
  network.set_lease_duration_s(0.5);
  network.set_max_participants(40);
  const std::string xml = CycloneXml(network);
  EXPECT_TRUE(Has(xml, "<NetworkInterface name=\"eth1\"/>")) << xml;
  EXPECT_TRUE(Has(xml, "<Peer address=\"192.168.1.10\"/>")) << xml;
  EXPECT_TRUE(Has(xml, "<Peer address=\"robot-host\"/>")) << xml;
  EXPECT_TRUE(Has(xml, "<MaxAutoParticipantIndex>39<")) << xml;
  EXPECT_TRUE(Has(xml, "<LeaseDuration>500ms</LeaseDuration>")) << xml;
  EXPECT_FALSE(Has(xml, "127.0.0.1")) << xml;
  EXPECT_FALSE(Has(xml, "MaxMessageSize")) << xml;  // Cyclone's defaults, sized for Ethernet

  network.set_interface("10.1.2.3");
  EXPECT_TRUE(Has(CycloneXml(network), "<NetworkInterface address=\"10.1.2.3\"/>"));
}

TEST(CycloneXml, MarkupInAddressesIsRejectedNamingTheField) {
  config::Network network;
  network.set_profile(config::Network::MULTI_MACHINE);
  network.add_peers("1.2.3.4");
  network.add_peers("x\"/><Evil");
  try {
    CycloneXml(network);
    FAIL() << "accepted markup";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(Has(e.what(), "runtime.network.peers[1]")) << e.what();
  }
}

// Cyclone itself accepts what we generate (an invalid option makes dds_create_domain fail).
TEST(CycloneXml, CycloneAcceptsBothProfiles) {
  config::Network loopback;
  EXPECT_NO_THROW({ Domain d(225, CycloneXml(loopback)); });
  config::Network multi;
  multi.set_profile(config::Network::MULTI_MACHINE);
  multi.set_interface("127.0.0.1");
  multi.add_peers("127.0.0.1");
  multi.set_lease_duration_s(1.5);
  EXPECT_NO_THROW({ Domain d(226, CycloneXml(multi)); });
}

config::Config Deployment(std::uint32_t agents, std::uint32_t observers = 0) {
  config::Config c;
  c.mutable_episode()->set_agents(agents);
  c.mutable_runtime()->set_observers(observers);
  return c;
}

// The node runtime's XML is sized by the deployment: 296 learners and 4 observers on one machine
// need participant indices up to 315 (300 + kParticipantsBesideLearners - 1), and their ports
// (10 + 2i, 11 + 2i above the domain's base) more than Cyclone's 250 ports per domain id.
TEST(CycloneXml, DeploymentSizeGrowsTheParticipantLimitAndThePortsPerDomain) {
  // 3 learners: indices 0..18 only (unicast discovery probes each of them every lease period).
  const std::string small = CycloneXml(Deployment(3), 10);
  EXPECT_TRUE(Has(small, "<MaxAutoParticipantIndex>18<")) << small;
  EXPECT_FALSE(Has(small, "<Ports>")) << small;  // Cyclone's defaults: tools still match
  config::Config headroom = Deployment(3);
  headroom.mutable_runtime()->mutable_network()->set_max_participants(100);
  EXPECT_EQ(CycloneXml(headroom, 10), CycloneXml(headroom.runtime().network()));

  const std::string big = CycloneXml(Deployment(296, 4), 10);
  EXPECT_TRUE(Has(big, "<MaxAutoParticipantIndex>315<")) << big;
  EXPECT_TRUE(Has(big, "<Ports><DomainGain>642</DomainGain></Ports>")) << big;
  // The highest index's data port stays below the next domain's first port.
  const PortPlan plan = PlanPorts(316, 10);
  EXPECT_EQ(plan.max_participant_index, 315u);
  EXPECT_LT(plan.highest_port, kPortBase + plan.domain_gain * 11 + 10);
  EXPECT_EQ(plan.highest_port, kPortBase + plan.domain_gain * 10 + 11 + 2 * 315);
  // Cyclone takes it and makes a participant with it (domain 10: this test's own).
  EXPECT_NO_THROW({
    Domain d(10, big);
    Participant p(d, "cyclone-xml-test");
  });
}

// A measuring observer takes the highest index the peers' SPDP reaches (cyclone_xml.hpp
// ParticipantIndex: MaxAutoParticipantIndex - 1): Cyclone binds that index's data port (base +
// gain * domain + 11 + 2 i), seen in /proc/net/udp.
TEST(CycloneXml, AnObserverCanTakeTheHighestParticipantIndexDiscoveryReaches) {
  const std::string xml = CycloneXml(Deployment(3), 10, std::nullopt, false,
                                     ParticipantIndex::kHighest);
  EXPECT_TRUE(Has(xml, "<ParticipantIndex>17</ParticipantIndex>")) << xml;
  EXPECT_TRUE(Has(xml, "<MaxAutoParticipantIndex>18<")) << xml;
  auto bound = [](std::uint32_t port) {
    char hex[8];
    std::snprintf(hex, sizeof hex, ":%04X ", port);
    std::ifstream udp("/proc/net/udp");
    for (std::string line; std::getline(udp, line);) {
      // "  sl  local_address rem_address ...": the local address is the second field.
      std::istringstream fields(line);
      std::string sl, local;
      fields >> sl >> local;
      if ((local + " ").find(hex) != std::string::npos) return true;
    }
    return false;
  };
  const std::uint32_t port = kPortBase + 250 * 10 + 11 + 2 * 17;
  ASSERT_FALSE(bound(port)) << "another process of domain 10 holds index 17";
  Domain d(10, xml);
  Participant p(d, "cyclone-xml-observer");
  EXPECT_TRUE(bound(port)) << "index 17's data port " << port;
}

TEST(CycloneXml, LearnersPerMachineSizesTheIndicesForOneMachinesShare) {
  config::Config c = Deployment(99);
  EXPECT_TRUE(Has(CycloneXml(c, 54), "<MaxAutoParticipantIndex>114<"));  // 99 + 16 - 1
  c.mutable_runtime()->mutable_network()->set_learners_per_machine(25);
  // On loopback every learner is on this machine: the setting is for MULTI_MACHINE only.
  EXPECT_TRUE(Has(CycloneXml(c, 54), "<MaxAutoParticipantIndex>114<"));
  c.mutable_runtime()->mutable_network()->set_profile(config::Network::MULTI_MACHINE);
  EXPECT_EQ(ParticipantsFor(c), 25u + kParticipantsBesideLearners);
  EXPECT_TRUE(Has(CycloneXml(c, 54), "<MaxAutoParticipantIndex>40<"));
  c.mutable_runtime()->mutable_network()->set_learners_per_machine(500);  // more than there are
  EXPECT_EQ(ParticipantsFor(c), 99u + kParticipantsBesideLearners);
}

TEST(CycloneXml, MaxParticipantsIsHeadroomWithinTheDomainsPorts) {
  config::Config c = Deployment(3);
  c.mutable_runtime()->mutable_network()->set_max_participants(1000);
  // Cyclone's 250 ports per domain hold indices 0..119: the headroom stops there.
  EXPECT_TRUE(Has(CycloneXml(c, 0), "<MaxAutoParticipantIndex>119<"));
  // Domain 232's ports end at 65535: index 62 is the last that fits.
  EXPECT_TRUE(Has(CycloneXml(c, 232), "<MaxAutoParticipantIndex>62<"));
}

TEST(CycloneXml, ADeploymentWhosePortsPass65535IsRefusedNamingTheDomain) {
  try {
    CycloneXml(Deployment(300), 100);
    FAIL() << "accepted ports beyond 65535";
  } catch (const config::ConfigError& e) {
    EXPECT_TRUE(Has(e.what(), "runtime.domain_id 100 with 316 participants")) << e.what();
    EXPECT_TRUE(Has(e.what(), "> 65535")) << e.what();
  }
  EXPECT_NO_THROW(CycloneXml(Deployment(300), 80));  // 7400 + 642 * 80 + 641 = 59401
}

TEST(CycloneXml, WriteBatchingOnlyWhenAskedForAndAccepted) {
  config::Network network;
  EXPECT_FALSE(Has(CycloneXml(network), "WriteBatch"));
  const std::string xml = CycloneXml(network, std::nullopt, true);
  EXPECT_TRUE(Has(xml, "<Internal><WriteBatch>true</WriteBatch>")) << xml;
  EXPECT_NO_THROW({ Domain d(227, xml); });
}

// Every socket asks for a 4 MiB receive buffer (the kernel grants up to net.core.rmem_max) and
// demands no minimum, so a machine with a smaller limit still starts.
TEST(CycloneXml, SocketsAskForALargeReceiveBufferAndDemandNoMinimum) {
  config::Network network;
  const std::string xml = CycloneXml(network);
  EXPECT_TRUE(Has(xml, "<SocketReceiveBufferSize max=\"4MiB\"/>")) << xml;
  EXPECT_FALSE(Has(xml, "min=")) << xml;
  EXPECT_NO_THROW({ Domain d(227, xml); });
}

// runtime.network.shared_memory: Cyclone's iceoryx section, off by default (the default XML is
// exactly as before), on with iceoryx's log quiet.
TEST(CycloneXml, SharedMemoryOnlyWhenAskedWithIceoryxQuiet) {
  config::Network network;
  EXPECT_FALSE(Has(CycloneXml(network), "SharedMemory")) << CycloneXml(network);
  network.set_shared_memory(true);
  const std::string xml = CycloneXml(network);
  EXPECT_TRUE(Has(xml, "<SharedMemory><Enable>true</Enable><LogLevel>warn</LogLevel>"
                       "</SharedMemory></Domain>"))
      << xml;
  config::Config config;
  config.mutable_runtime()->mutable_network()->set_shared_memory(true);
  EXPECT_TRUE(Has(CycloneXml(config, 183), "<SharedMemory><Enable>true</Enable>"));
}

TEST(CycloneXml, SecurityOffAddsNothingAndOnNamesThisNodesIdentity) {
  config::LoadedConfig loaded;
  EXPECT_FALSE(SecurityFilesFor(loaded, "agent-1").has_value());
  EXPECT_FALSE(Has(CycloneXml(loaded.config.runtime().network()), "<Security>"));

  const auto dir = std::filesystem::temp_directory_path() /
                   ("brids_cyclone_xml_security_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir / "identities");
  for (const char* f : {"ca.cert.pem", "governance.p7s", "permissions.p7s",
                        "identities/agent-1.cert.pem", "identities/agent-1.key.pem"}) {
    std::ofstream(dir / f) << "x";
  }
  loaded.config.mutable_security()->set_enabled(true);
  loaded.config.mutable_security()->set_dir(dir.string());
  const auto files = SecurityFilesFor(loaded, "agent-1");
  ASSERT_TRUE(files.has_value());
  const std::string xml = CycloneXml(loaded.config.runtime().network(), files);
  EXPECT_TRUE(
      Has(xml, "<IdentityCertificate>file:" + (dir / "identities/agent-1.cert.pem").string() +
                   "</IdentityCertificate>"))
      << xml;
  EXPECT_TRUE(Has(xml, "<PrivateKey>file:" + (dir / "identities/agent-1.key.pem").string())) << xml;
  EXPECT_TRUE(Has(xml, "<Permissions>file:" + (dir / "permissions.p7s").string())) << xml;
  EXPECT_TRUE(Has(xml, "<Governance>file:" + (dir / "governance.p7s").string())) << xml;
  EXPECT_TRUE(Has(xml, "<PermissionsCA>file:" + (dir / "ca.cert.pem").string())) << xml;

  // Another node has no identity there: the error names the missing file.
  try {
    (void)SecurityFilesFor(loaded, "agent-2");
    FAIL() << "agent-2 has no identity";
  } catch (const config::ConfigError& e) {
    EXPECT_TRUE(Has(e.what(), "identities/agent-2.cert.pem does not exist")) << e.what();
  }
  loaded.config.mutable_security()->clear_dir();
  EXPECT_THROW((void)SecurityFilesFor(loaded, "agent-1"), config::ConfigError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace brids::dds
