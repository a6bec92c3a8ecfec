// The schema version moves with the members: the fingerprint the generator computed from
// idl/wire/brids.idl must be the one listed for WIRE_SCHEMA_VERSION in schema_versions.txt,
// so appending a member without bumping the version (or bumping it without recording the new
// members) fails here. Also pins the generated reflection the recorder and export rely on.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "idl/wire/wire_types.hpp"

namespace brids::wire {
namespace {

std::map<std::uint32_t, std::string> ListedVersions() {
  std::ifstream in(std::string(BRIDS_SOURCE_DIR) + "/idl/wire/schema_versions.txt");
  EXPECT_TRUE(in) << "idl/wire/schema_versions.txt not found";
  std::map<std::uint32_t, std::string> versions;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::uint32_t version = 0;
    std::string fingerprint, rest;
    fields >> version >> fingerprint >> rest;
    EXPECT_TRUE(version > 0 && fingerprint.size() == 16 && rest.empty())
        << "schema_versions.txt:" << lineno << ": expected 'VERSION FINGERPRINT', got '" << line
        << "'";
    EXPECT_TRUE(versions.empty() || version > versions.rbegin()->first)
        << "schema_versions.txt:" << lineno << ": versions must increase";
    versions[version] = fingerprint;
  }
  return versions;
}

TEST(WireSchema, VersionAndMembersAgree) {
  const auto versions = ListedVersions();
  const auto it = versions.find(kWireSchemaVersion);
  ASSERT_NE(it, versions.end()) << "WIRE_SCHEMA_VERSION " << kWireSchemaVersion
                                << " is not listed in idl/wire/schema_versions.txt: add the line '"
                                << kWireSchemaVersion << " " << kWireSchemaFingerprint << "'";
  EXPECT_EQ(it->second, kWireSchemaFingerprint)
      << "the members of idl/wire/brids.idl changed but WIRE_SCHEMA_VERSION is still "
      << kWireSchemaVersion << ": bump it and add the line '" << kWireSchemaVersion + 1 << " "
      << kWireSchemaFingerprint << "' to idl/wire/schema_versions.txt";
  EXPECT_EQ(versions.rbegin()->first, kWireSchemaVersion)
      << "schema_versions.txt lists a version newer than the IDL's";
  std::set<std::string> distinct;
  for (const auto& [v, fp] : versions) {
    EXPECT_TRUE(distinct.insert(fp).second) << "version " << v << " repeats an older fingerprint";
  }
}

template <typename T>
std::vector<std::string> VisitedNames() {
  std::vector<std::string> names;
  ForEachMember(T{}, [&](std::string_view name, const auto&) { names.emplace_back(name); });
  return names;
}

template <typename T>
std::vector<std::string> DescribedNames() {
  return {Describe<T>::kMembers.begin(), Describe<T>::kMembers.end()};
}

TEST(WireSchema, GeneratedTypesFollowTheIdl) {
  // Members in IDL order with the IDL's names, for every topic type.
#define BRIDS_EXPECT_MEMBERS(T)                            \
  EXPECT_EQ(VisitedNames<T>(), DescribedNames<T>()) << #T; \
  EXPECT_EQ(Describe<T>::kName, "brids::wire::" #T);       \
  EXPECT_TRUE(Describe<T>::kTopicType) << #T;
  BRIDS_WIRE_TOPIC_TYPES(BRIDS_EXPECT_MEMBERS)
#undef BRIDS_EXPECT_MEMBERS
  EXPECT_FALSE(Describe<AgentScore>::kTopicType);
  const std::vector<std::string> pose = {"entity_id", "kind",  "x_mm",     "y_mm",   "theta_rad",
                                         "episode",   "frame", "stamp_ns", "source", "quality"};
  EXPECT_EQ(VisitedNames<Pose>(), pose);
  // @default in the IDL becomes the C++ default; others are zero / the first enumerator.
  EXPECT_EQ(Pose{}.quality, 1.0);
  EXPECT_TRUE(EStop{}.engaged);
  EXPECT_EQ(Telemetry{}.stop_reason, RobotStopReason::kNone);
  EXPECT_EQ(static_cast<std::uint32_t>(RobotStopReason::kOutsideFence), 6u);
  EXPECT_TRUE(IsKnown(LinkState::kDegraded));
  EXPECT_FALSE(IsKnown(static_cast<LinkState>(kLinkStateCount)));
  // The IDL text travels with the types (the schema of recorded channels).
  EXPECT_NE(kWireIdl.find("struct Pose"), std::string_view::npos);
}

}  // namespace
}  // namespace brids::wire
