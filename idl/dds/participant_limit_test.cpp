// The config loader refuses, at load and at the field, a deployment whose participants do not
// fit one machine's ports (config::MaxParticipantsPerMachine, config::ParticipantsPerMachine);
// the node runtime sizes and plans the same ports for Cyclone (ParticipantsFor, PlanPorts).
// idl/config cannot call idl/dds, so the two are written twice: this test holds them to one
// rule, for every domain id a node accepts.
#include <gtest/gtest.h>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"

namespace brids::dds {
namespace {

TEST(ParticipantLimit, TheLoadersLimitIsWherePlanPortsStopsForEveryDomain) {
  for (std::uint32_t domain = 0; domain <= 232; ++domain) {
    const std::uint32_t most = config::MaxParticipantsPerMachine(domain);
    ASSERT_GE(most, 1u) << "domain " << domain;
    EXPECT_NO_THROW(PlanPorts(most, domain)) << "domain " << domain << ", " << most;
    EXPECT_LE(PlanPorts(most, domain).highest_port, 65535u) << "domain " << domain;
    EXPECT_THROW(PlanPorts(most + 1, domain), config::ConfigError)
        << "domain " << domain << ", " << most + 1;
  }
}

TEST(ParticipantLimit, TheLoaderCountsAMachinesParticipantsAsTheXmlSizesThem) {
  EXPECT_EQ(config::kParticipantsPerMachineBesideLearners, kParticipantsBesideLearners);
  for (const auto profile : {config::Network::LOOPBACK, config::Network::MULTI_MACHINE}) {
    for (const std::uint32_t agents : {1u, 3u, 99u, 100u, 1000u}) {
      for (const std::uint32_t per_machine : {0u, 1u, 25u, 100u, 2000u}) {
        for (const std::uint32_t observers : {0u, 3u}) {
          config::Config c;
          c.mutable_episode()->set_agents(agents);
          c.mutable_runtime()->set_observers(observers);
          c.mutable_runtime()->mutable_network()->set_profile(profile);
          c.mutable_runtime()->mutable_network()->set_learners_per_machine(per_machine);
          EXPECT_EQ(config::ParticipantsPerMachine(c), ParticipantsFor(c))
              << profile << " " << agents << " " << per_machine << " " << observers;
        }
      }
    }
  }
}

}  // namespace
}  // namespace brids::dds
