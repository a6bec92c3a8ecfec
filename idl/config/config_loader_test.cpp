#include "idl/config/config_loader.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

namespace brids::config {
namespace {

std::string ErrorOf(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    ParseConfig(text, "test.pbtxt", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigLoader, EmptyFileGivesSchemaDefaults) {
  const LoadedConfig c = ParseConfig("", "empty.pbtxt");
  EXPECT_EQ(c.config.world().arena().width_mm(), 2200);
  EXPECT_EQ(c.config.world().goal().x_mm(), 1500);
  EXPECT_EQ(c.config.episode().iterations(), 500u);
  EXPECT_EQ(c.config.sharing().strategy(), "score_weighted");
}

TEST(ConfigLoader, SyntaxErrorNamesFileLineColumn) {
  const std::string e = ErrorOf("world {\n  arena { width_mm: 10x }\n}\n");
  EXPECT_NE(e.find("test.pbtxt:2:"), std::string::npos) << e;
}

TEST(ConfigLoader, UnknownFieldNamesFileLineColumnAndField) {
  const std::string e = ErrorOf("learning {\n  q { alpah: 0.1 }\n}\n");
  EXPECT_NE(e.find("test.pbtxt:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("alpah"), std::string::npos) << e;
}

TEST(ConfigLoader, WrongTypeIsRejected) {
  const std::string e = ErrorOf("episode { iterations: \"many\" }");
  EXPECT_NE(e.find("test.pbtxt:1:"), std::string::npos) << e;
}

TEST(ConfigLoader, OutOfRangeNamesPlaceFieldAndBound) {
  const std::string e = ErrorOf("learning {\n  q {\n    alpha: 1.5\n  }\n}\n");
  EXPECT_NE(e.find("test.pbtxt:3:5"), std::string::npos) << e;
  EXPECT_NE(e.find("learning.q.alpha"), std::string::npos) << e;
  EXPECT_NE(e.find("maximum 1"), std::string::npos) << e;
}

TEST(ConfigLoader, NanAndInfAreRejected) {
  EXPECT_NE(ErrorOf("learning { q { gamma: nan } }").find("finite"), std::string::npos);
  EXPECT_NE(ErrorOf("world { goal { x_mm: inf } }").find("finite"), std::string::npos);
}

TEST(ConfigLoader, RepeatedElementsAreCheckedWithTheirIndex) {
  const std::string e = ErrorOf("learning { state { distance_edges_mm: [10, -3] } }");
  EXPECT_NE(e.find("distance_edges_mm[1]"), std::string::npos) << e;
}

TEST(ConfigLoader, CrossFieldRules) {
  EXPECT_NE(ErrorOf("world { goal { x_mm: 5000 } }").find("outside the arena"), std::string::npos);
  EXPECT_NE(ErrorOf("learning { state { distance_edges_mm: [30, 10] } }").find("ascending"),
            std::string::npos);
  EXPECT_NE(ErrorOf("world { start { robot_ring_min_mm: 500 robot_ring_max_mm: 100 } }")
                .find("robot_ring_min_mm"),
            std::string::npos);
}

TEST(ConfigLoader, RequiredFieldsOfPresentMessages) {
  const std::string e = ErrorOf("world { start { insect { x_mm: 10 } } }");
  EXPECT_NE(e.find("world.start.insect.y_mm"), std::string::npos) << e;
}

TEST(ConfigLoader, OverridesApplyAndAreChecked) {
  const LoadedConfig c =
      ParseConfig("", "t.pbtxt",
                  {"learning.q.alpha=0.5", "learning.state.frame=WORLD",
                   "learning.state.distance_edges_mm=5,20,50", "sharing.strategy=equal",
                   "sharing.expertise_fis_file=\"x.fis\""});
  EXPECT_EQ(c.config.sharing().strategy(), "equal");
  EXPECT_EQ(c.config.sharing().expertise_fis_file(), "x.fis");
  EXPECT_DOUBLE_EQ(c.config.learning().q().alpha(), 0.5);
  EXPECT_EQ(c.config.learning().state().frame(), StateSpace::WORLD);
  ASSERT_EQ(c.config.learning().state().distance_edges_mm_size(), 3);
  EXPECT_EQ(c.config.learning().state().distance_edges_mm(2), 50);
  EXPECT_NE(ErrorOf("", {"learning.q.alpha=2"}).find("maximum"), std::string::npos);
  EXPECT_NE(ErrorOf("", {"learning.q.alhpa=2"}).find("no field 'alhpa'"), std::string::npos);
  EXPECT_NE(ErrorOf("", {"learning.q.alpha=abc"}).find("cannot parse"), std::string::npos);
  EXPECT_NE(ErrorOf("", {"noequals"}).find("override 'noequals'"), std::string::npos);
}

TEST(ConfigLoader, OverridesIndexListEntries) {
  const std::string two_agents = "world { agent { id: 1 } agent { id: 2 pose_noise_mm: 5 } }";
  const LoadedConfig c = ParseConfig(
      two_agents, "t.pbtxt",
      {"world.agent[1].speed_factor=0.5", "world.agent[0].pose_bias_x_mm=50",
       "learning.state.distance_edges_mm=10,30,60,100", "learning.state.distance_edges_mm[2]=75"});
  ASSERT_EQ(c.config.world().agent_size(), 2);
  EXPECT_EQ(c.config.world().agent(1).id(), 2u);
  EXPECT_DOUBLE_EQ(c.config.world().agent(1).speed_factor(), 0.5);
  EXPECT_DOUBLE_EQ(c.config.world().agent(1).pose_noise_mm(), 5);  // the rest of the entry stays
  EXPECT_DOUBLE_EQ(c.config.world().agent(0).speed_factor(), 1.0);
  EXPECT_DOUBLE_EQ(c.config.world().agent(0).pose_bias_x_mm(), 50);
  ASSERT_EQ(c.config.learning().state().distance_edges_mm_size(), 4);
  EXPECT_EQ(c.config.learning().state().distance_edges_mm(1), 30);
  EXPECT_EQ(c.config.learning().state().distance_edges_mm(2), 75);
  EXPECT_EQ(c.config.learning().state().distance_edges_mm(3), 100);

  // Index == size appends an entry (then checked like any other: the id is required).
  const LoadedConfig grown =
      ParseConfig(two_agents, "t.pbtxt",
                  {"episode.agents=3", "world.agent[2].id=3", "world.agent[2].speed_factor=0.25"});
  ASSERT_EQ(grown.config.world().agent_size(), 3);
  EXPECT_EQ(grown.config.world().agent(2).id(), 3u);
  EXPECT_DOUBLE_EQ(grown.config.world().agent(2).speed_factor(), 0.25);
  const LoadedConfig edges = ParseConfig(
      "", "t.pbtxt",
      {"learning.state.distance_edges_mm=10", "learning.state.distance_edges_mm[1]=20"});
  ASSERT_EQ(edges.config.learning().state().distance_edges_mm_size(), 2);
  EXPECT_EQ(edges.config.learning().state().distance_edges_mm(1), 20);
  // A string list entry may be given bare.
  Config r;
  ApplyOverride(r, "runtime.network.peers[0]=host\"a");
  ASSERT_EQ(r.runtime().network().peers_size(), 1);
  EXPECT_EQ(r.runtime().network().peers(0), "host\"a");
}

TEST(ConfigLoader, OverrideIndexErrorsNameThePathAndTheIndex) {
  const std::string two_agents = "world { agent { id: 1 } agent { id: 2 } }";
  const std::string range = ErrorOf(two_agents, {"world.agent[3].speed_factor=0.5"});
  EXPECT_NE(range.find("world.agent[3]"), std::string::npos) << range;
  EXPECT_NE(range.find("index 3 is out of range"), std::string::npos) << range;
  EXPECT_NE(range.find("2 entries"), std::string::npos) << range;
  const std::string values = ErrorOf("", {"learning.state.distance_edges_mm[5]=1"});
  EXPECT_NE(values.find("learning.state.distance_edges_mm[5]: index 5"), std::string::npos)
      << values;
  EXPECT_NE(values.find("0 entries"), std::string::npos) << values;
  EXPECT_NE(ErrorOf(two_agents, {"world.agent.speed_factor=0.5"}).find("index it"),
            std::string::npos);
  EXPECT_NE(ErrorOf("", {"learning.q[0].alpha=0.5"}).find("not a list"), std::string::npos);
  EXPECT_NE(ErrorOf("", {"learning.q.alpha[0]=0.5"}).find("not a list"), std::string::npos);
  EXPECT_NE(ErrorOf(two_agents, {"world.agent[0]=1"}).find("is a section"), std::string::npos);
  for (const char* bad : {"world.agent[].id=1", "world.agent[-1].id=1", "world.agent[x].id=1",
                          "world.agent[0.id=1", "world.agent]0[.id=1"}) {
    EXPECT_NE(ErrorOf(two_agents, {bad}).find("index"), std::string::npos) << bad;
  }
  // The indexed entry is checked like the file's own: speed_factor has a minimum.
  EXPECT_NE(ErrorOf(two_agents, {"world.agent[1].speed_factor=0"}).find("world.agent"),
            std::string::npos);
}

TEST(ConfigLoader, MissingFileIsAClearError) {
  try {
    LoadConfig("definitely/not/here.pbtxt");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
}

TEST(ConfigLoader, ResolveIsRelativeToTheConfigFile) {
  LoadedConfig c;
  c.file = "deploy/config/sim.pbtxt";
  EXPECT_EQ(c.Resolve("../fuzzy/reward.fis"), std::filesystem::path("deploy/fuzzy/reward.fis"));
  EXPECT_EQ(c.Resolve("/abs/x"), std::filesystem::path("/abs/x"));
}

// A scratch directory of config files, removed at the end.
struct ConfigDir {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("brids_config_base_" + std::to_string(getpid()));
  ConfigDir() { std::filesystem::create_directories(dir); }
  ~ConfigDir() { std::filesystem::remove_all(dir); }
  std::filesystem::path Write(const std::string& name, const std::string& text) const {
    std::ofstream(dir / name) << text;
    return dir / name;
  }
};

std::string LoadError(const std::filesystem::path& file) {
  try {
    LoadConfig(file);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigLoader, BaseFileIsAmendedFieldByFieldAndListsReplaceWhole) {
  ConfigDir d;
  d.Write("base.pbtxt",
          "world { goal { x_mm: 1500 y_mm: 1000 } }\n"
          "episode { agents: 3 iterations: 500 }\n"
          "runtime { launch { node { kind: \"simulator\" } node { kind: \"agent\" } } }\n");
  const auto overlay = d.Write("overlay.pbtxt",
                               "base: \"base.pbtxt\"\n"
                               "episode { agents: 5 }\n"
                               "runtime { launch { node { kind: \"bridge\" } } }\n");
  const LoadedConfig c = LoadConfig(overlay);
  EXPECT_EQ(c.config.world().goal().x_mm(), 1500);        // from the base
  EXPECT_EQ(c.config.episode().iterations(), 500u);       // from the base, beside...
  EXPECT_EQ(c.config.episode().agents(), 5u);             // ...the amended field
  ASSERT_EQ(c.config.runtime().launch().node_size(), 1);  // the list replaced, not appended
  EXPECT_EQ(c.config.runtime().launch().node(0).kind(), "bridge");
  EXPECT_EQ(c.file, overlay);  // relative paths resolve against the amending file
}

// sharing.every_iterations (issue 20) exists in the in-process runner and the study only: the
// distributed deployment (the default) refuses it at load, naming the place and the setting;
// kInProcess accepts it; 0 (the default) is accepted everywhere.
TEST(ConfigLoader, SharingWithinEpisodesIsRefusedForTheDistributedNodes) {
  const std::string text = "sharing {\n  strategy: \"equal\"\n  every_iterations: 50\n}\n";
  const std::string e = ErrorOf(text);
  EXPECT_NE(e.find("test.pbtxt:3:3: sharing.every_iterations: 50"), std::string::npos) << e;
  EXPECT_NE(e.find("only in the in-process runner and the study"), std::string::npos) << e;
  EXPECT_EQ(ParseConfig(text, "t.pbtxt", {}, Deployment::kInProcess)
                .config.sharing()
                .every_iterations(),
            50u);
  EXPECT_EQ(ErrorOf("sharing { every_iterations: 0 }"), "");
  // From an override, from a base file, and in CheckConfig of a built config.
  const std::string o = ErrorOf("", {"sharing.every_iterations=25"});
  EXPECT_NE(o.find("test.pbtxt (with overrides): sharing.every_iterations: 25"),
            std::string::npos)
      << o;
  EXPECT_EQ(ErrorOf(text, {"sharing.every_iterations=0"}), "");  // the final value counts
  EXPECT_NO_THROW(ParseConfig("", "t.pbtxt", {"sharing.every_iterations=25"},
                              Deployment::kInProcess));
  ConfigDir d;
  d.Write("share_base.pbtxt", text);
  const auto amending = d.Write("share.pbtxt", "base: \"share_base.pbtxt\"\n");
  EXPECT_NE(LoadError(amending).find("sharing.every_iterations: 50"), std::string::npos);
  EXPECT_NO_THROW(LoadConfig(amending, {}, Deployment::kInProcess));
  Config built;
  built.mutable_sharing()->set_every_iterations(10);
  EXPECT_THROW(CheckConfig(built, "built"), ConfigError);
  EXPECT_NO_THROW(CheckConfig(built, "built", Deployment::kInProcess));
}

// The insect is entity 0 on the wire (schema 8), so robot ids 1..N cap nothing: 100 and
// 1 000 learners load for the distributed nodes (before: refused above 99).
TEST(ConfigLoader, ADistributedDeploymentOf100And1000LearnersLoads) {
  EXPECT_EQ(ErrorOf("episode {\n  agents: 100\n}\n"), "");
  EXPECT_EQ(ErrorOf("", {"episode.agents=250"}), "");
  EXPECT_EQ(ErrorOf("episode { agents: 1000 }"), "");  // domain 0: 29 063 per machine fit
  EXPECT_EQ(ErrorOf("runtime { domain_id: 9 } episode { agents: 1000 }"), "");
}

// Cyclone's unicast ports of participant index i in domain d: 7400 + gain d + 10 + 2i and
// + 11 + 2i (gain 250, grown past 120 participants so no index reaches the next domain's
// base): the most participants whose ports stay <= 65535, worked out by hand.
TEST(ConfigLoader, MaxParticipantsPerMachineIsWhereThePortsPass65535) {
  // domain 0: gain 2P + 10 > 250, 7400 + 11 + 2 (P - 1) <= 65535: P <= 29063.
  EXPECT_EQ(MaxParticipantsPerMachine(0), 29063u);
  // domain 54: (2P + 10) 54 + 2P <= 58126: P <= 523 (523: port 65479; 524: 65589).
  EXPECT_EQ(MaxParticipantsPerMachine(54), 523u);
  EXPECT_EQ(MaxParticipantsPerMachine(9), 2901u);
  EXPECT_EQ(MaxParticipantsPerMachine(189), 147u);
  // domain 232: gain 250 (base 65400) leaves 63 indices; a grown gain would leave fewer.
  EXPECT_EQ(MaxParticipantsPerMachine(232), 63u);
}

// What really cannot work is refused at the field: more participants on one machine than its
// ports hold in that domain. Every learner may be on one machine unless MULTI_MACHINE names
// learners_per_machine, which is then the field named.
TEST(ConfigLoader, ParticipantsBeyondAMachinesPortsAreRefusedAtTheField) {
  // domain 54 holds 523 participants per machine: 507 learners + 16.
  EXPECT_EQ(ErrorOf("runtime { domain_id: 54 }\nepisode {\n  agents: 507\n}\n"), "");
  const std::string e = ErrorOf("runtime { domain_id: 54 }\nepisode {\n  agents: 508\n}\n");
  EXPECT_NE(e.find("test.pbtxt:3:3: episode.agents: 508: 524 participants on one machine"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("in runtime.domain_id 54"), std::string::npos) << e;
  EXPECT_NE(e.find("at most 523 participants, 507 learners, per machine"), std::string::npos) << e;
  // Observers are participants of the machine too.
  EXPECT_NE(ErrorOf("runtime { domain_id: 54 observers: 1 } episode { agents: 507 }")
                .find("at most 523 participants, 506 learners"),
            std::string::npos);
  // Spread over machines: the most learners one machine runs is what counts.
  const std::string spread =
      "runtime {\n  domain_id: 54\n  network {\n    profile: MULTI_MACHINE\n"
      "    learners_per_machine: 600\n  }\n}\nepisode { agents: 1000 }\n";
  const std::string m = ErrorOf(spread);
  EXPECT_NE(m.find("test.pbtxt:5:5: runtime.network.learners_per_machine: 600: 616 "
                   "participants on one machine"),
            std::string::npos)
      << m;
  EXPECT_EQ(ErrorOf(spread, {"runtime.network.learners_per_machine=50"}), "");
  // LOOPBACK ignores learners_per_machine: every learner is on this machine.
  EXPECT_NE(ErrorOf("runtime { domain_id: 54 network { learners_per_machine: 50 } } "
                    "episode { agents: 1000 }")
                .find("episode.agents: 1000"),
            std::string::npos);
  // The in-process runner has no DDS.
  EXPECT_NO_THROW(ParseConfig("runtime { domain_id: 232 } episode { agents: 1000 }", "t.pbtxt",
                              {}, Deployment::kInProcess));
}

// The tracker publishes the beetle as perception.beetle.entity_id; the nodes take only the
// wire's insect id (0 since schema 8). A lab config that states the old 100 is refused at the
// line rather than leave every node rejecting the beetle's poses.
TEST(ConfigLoader, ABeetleEntityIdOtherThanTheWiresIsRefusedForTheNodes) {
  EXPECT_EQ(ParseConfig("", "t.pbtxt").config.perception().beetle().entity_id(), kInsectEntityId);
  const std::string text = "perception {\n  beetle {\n    entity_id: 100\n  }\n}\n";
  const std::string e = ErrorOf(text);
  EXPECT_NE(e.find("test.pbtxt:3:5: perception.beetle.entity_id: 100: the nodes take the beetle "
                   "as entity 0"),
            std::string::npos)
      << e;
  EXPECT_EQ(ErrorOf("perception { beetle { entity_id: 0 } }"), "");
  EXPECT_NO_THROW(ParseConfig(text, "t.pbtxt", {}, Deployment::kInProcess));
}

TEST(ConfigLoader, BaseErrorsNameTheFileTheyAreIn) {
  ConfigDir d;
  d.Write("bad_base.pbtxt", "episode {\n  agents: 0\n}\n");
  const auto overlay = d.Write("o1.pbtxt", "base: \"bad_base.pbtxt\"\n");
  EXPECT_NE(LoadError(overlay).find("bad_base.pbtxt:2:3: episode.agents"), std::string::npos)
      << LoadError(overlay);
  const auto missing = d.Write("o2.pbtxt", "\nbase: \"nowhere.pbtxt\"\n");
  // Both files named, and where it looked.
  EXPECT_NE(LoadError(missing).find("o2.pbtxt:2:1: base 'nowhere.pbtxt' not found (looked in " +
                                    d.dir.string() + ";"),
            std::string::npos)
      << LoadError(missing);
  const auto absolute =
      d.Write("o4.pbtxt", "base: \"" + (d.dir / "gone" / "b.pbtxt").string() + "\"\n");
  EXPECT_NE(
      LoadError(absolute).find("o4.pbtxt:1:1: base '" + (d.dir / "gone" / "b.pbtxt").string() +
                               "' not found (looked in " + (d.dir / "gone").string() + ")"),
      std::string::npos)
      << LoadError(absolute);
  const auto cycle = d.Write("cycle.pbtxt", "base: \"cycle.pbtxt\"\n");
  EXPECT_NE(LoadError(cycle).find("a cycle of bases"), std::string::npos) << LoadError(cycle);
  // An amended value is checked like any other, at its own line.
  d.Write("good_base.pbtxt", "episode { agents: 3 }\n");
  const auto bad = d.Write("o3.pbtxt", "base: \"good_base.pbtxt\"\nepisode { agents: 0 }\n");
  EXPECT_NE(LoadError(bad).find("o3.pbtxt:2:"), std::string::npos) << LoadError(bad);
}

// A base in another folder keeps its paths: each relative path resolves against the folder of
// the file that states it, and the schema's defaults against the first file of the chain.
TEST(ConfigLoader, RelativePathsResolveAgainstTheFileThatStatesThem) {
  ConfigDir d;
  std::filesystem::create_directories(d.dir / "shipped");
  std::filesystem::create_directories(d.dir / "mid");
  std::filesystem::create_directories(d.dir / "copy");
  d.Write("shipped/root.pbtxt",
          "learning { reward { fis_file: \"../fuzzy/r.fis\" } }\n"
          "perception { calibration { intrinsics_file: \"cal/i.yaml\" } }\n"
          "bridge { robot { robot_id: 1 device: \"pty1\" } robot { robot_id: 2 device: "
          "\"/dev/rfcomm1\" } }\n"
          "security { dir: \"certs\" }\n");
  d.Write("shipped/same.pbtxt", "base: \"root.pbtxt\"\n");
  d.Write("mid/mid.pbtxt",
          "base: \"../shipped/root.pbtxt\"\nperception { calibration { homography_file: "
          "\"h.yaml\" } }\n");
  const auto copy = d.Write("copy/my.pbtxt",
                            "base: \"../mid/mid.pbtxt\"\n"
                            "perception { source { path: \"video.avi\" } }\n"
                            "security { enabled: false }\n");
  const LoadedConfig c = LoadConfig(copy);
  const auto at = [&](const std::string& rel) { return (d.dir / rel).lexically_normal(); };
  EXPECT_EQ(c.Resolve(c.config.learning().reward().fis_file()), at("fuzzy/r.fis"));
  EXPECT_EQ(c.Resolve(c.config.sharing().expertise_fis_file()), at("fuzzy/expertise.fis"))
      << "a schema default means the root base's folder, not the copy's";
  EXPECT_EQ(c.Resolve(c.config.perception().calibration().intrinsics_file()),
            at("shipped/cal/i.yaml"));
  EXPECT_EQ(c.Resolve(c.config.perception().calibration().homography_file()), at("mid/h.yaml"));
  EXPECT_EQ(c.Resolve(c.config.perception().source().path()), at("copy/video.avi"));
  EXPECT_EQ(c.Resolve(c.config.bridge().robot(0).device()), at("shipped/pty1"));
  EXPECT_EQ(c.config.bridge().robot(1).device(), "/dev/rfcomm1");
  EXPECT_EQ(c.Resolve(c.config.security().dir()), at("shipped/certs"));
  // A base in the same folder leaves the strings as written.
  const LoadedConfig same = LoadConfig(d.dir / "shipped" / "same.pbtxt");
  EXPECT_EQ(same.config.learning().reward().fis_file(), "../fuzzy/r.fis");
  EXPECT_EQ(same.config.sharing().expertise_fis_file(), "../fuzzy/expertise.fis");
  EXPECT_EQ(same.config.bridge().robot(0).device(), "pty1");
  // A shipped config copied elsewhere, its base named by an absolute path: the base's paths.
  const std::filesystem::path shipped = std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy";
  const auto copied =
      d.Write("copy/sim.pbtxt", "base: \"" + (shipped / "config" / "sim_local.pbtxt").string() +
                                    "\"\nepisode { episodes: 1 }\n");
  const LoadedConfig sim = LoadConfig(copied);
  EXPECT_EQ(sim.Resolve(sim.config.learning().reward().fis_file()),
            (shipped / "fuzzy" / "reward.fis").lexically_normal());
  EXPECT_EQ(sim.Resolve(sim.config.sharing().expertise_fis_file()),
            (shipped / "fuzzy" / "expertise.fis").lexically_normal());
}

// Every string field that names a file or folder has a decision: ConfigPathFields (relative to
// the file that states it) or one of the few that are the program's (the working directory).
TEST(ConfigLoader, EveryPathFieldOfTheSchemaSaysWhatItIsRelativeTo) {
  namespace pb = google::protobuf;
  const std::set<std::string> working_directory{"brids.config.Run.out_dir",
                                                "brids.config.Evaluation.policy_file",
                                                "brids.config.Config.base"};
  std::set<const pb::Descriptor*> seen;
  std::vector<const pb::Descriptor*> todo{Config::descriptor()};
  int paths = 0;
  while (!todo.empty()) {
    const pb::Descriptor* d = todo.back();
    todo.pop_back();
    if (!seen.insert(d).second) continue;
    for (int i = 0; i < d->field_count(); ++i) {
      const pb::FieldDescriptor* f = d->field(i);
      if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) todo.push_back(f->message_type());
      if (f->cpp_type() != pb::FieldDescriptor::CPPTYPE_STRING) continue;
      const std::string& n = f->name();
      const auto ends = [&](const std::string& x) {
        return n.size() >= x.size() && n.compare(n.size() - x.size(), x.size(), x) == 0;
      };
      const bool looks_like_a_path =
          ends("file") || ends("dir") || ends("path") || ends("device") || n == "base";
      const bool marked = IsConfigPath(f);
      paths += marked;
      if (looks_like_a_path) {
        EXPECT_TRUE(marked || working_directory.count(f->full_name()) == 1) << f->full_name();
      }
      EXPECT_FALSE(marked && working_directory.count(f->full_name()) == 1) << f->full_name();
    }
  }
  EXPECT_EQ(paths, 8);
}

TEST(ConfigLoader, UnknownLaunchNodeKindIsRefusedWithItsPlaceAndTheValidKinds) {
  const std::string text =
      "runtime {\n  launch {\n    node { kind: \"simulator\" }\n"
      "    node { kind: \"agnet\" }\n  }\n}\n";
  const std::string e = ErrorOf(text);
  EXPECT_NE(e.find("test.pbtxt:4:12: runtime.launch.node[1].kind: unknown node kind 'agnet' "
                   "(valid: agent, bridge, coordinator,"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("tracker, viewer, web; or set 'program'"), std::string::npos) << e;
  // A node with 'program' runs anything; every listed kind is accepted.
  EXPECT_EQ(ErrorOf("runtime { launch { node { kind: \"helper\" program: \"sh\" } } }"), "");
  for (const auto& kind : NodeKinds()) {
    EXPECT_EQ(ErrorOf("runtime { launch { node { kind: \"" + kind + "\" } } }"), "") << kind;
  }
  // Also through an override.
  const std::string o = ErrorOf("runtime { launch { node { kind: \"agent\" } } }",
                                {"runtime.launch.node[0].kind=tracr"});
  EXPECT_NE(o.find("runtime.launch.node[0].kind: unknown node kind 'tracr'"), std::string::npos)
      << o;
}

// The one place configuration (and .fis) messages are made printable: a control byte from a
// file is escaped, never echoed raw to a terminal; printable UTF-8 passes.
TEST(ConfigError, UnprintableBytesAreEscaped) {
  EXPECT_EQ(std::string(ConfigError("a\x07"
                                    "b\tc\x1b[2J\x7f")
                            .what()),
            "a\\x07b\\x09c\\x1b[2J\\x7f");
  EXPECT_EQ(EscapeUnprintable("caf\xc3\xa9 5 \xc2\xb5m \xe2\x82\xac \xf0\x9f\x90\x9e"),
            "caf\xc3\xa9 5 \xc2\xb5m \xe2\x82\xac \xf0\x9f\x90\x9e");
  // Not UTF-8: a stray continuation byte, a lone lead byte at the end, an overlong '/', a
  // surrogate, a C1 control (U+0085), a byte that never appears in UTF-8.
  EXPECT_EQ(EscapeUnprintable("\x80|\xc3|\xc0\xaf|\xed\xa0\x80|\xc2\x85|\xff|\xe2\x82"),
            "\\x80|\\xc3|\\xc0\\xaf|\\xed\\xa0\\x80|\\xc2\\x85|\\xff|\\xe2\\x82");
  EXPECT_EQ(EscapeUnprintable(std::string("nul\0byte", 8)), "nul\\x00byte");
  // A bad config text: the loader's message (protobuf's, with the file's line) is escaped too.
  try {
    ParseConfig("episode {\n  agents: 3\x01\n}\n", "ctl.pbtxt");
    ADD_FAILURE() << "a control byte accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).find('\x01'), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ctl.pbtxt:2:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace brids::config
