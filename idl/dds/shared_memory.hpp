// iceoryx shared memory (runtime.network.shared_memory): what Cyclone DDS 0.10 carries over
// it, what it needs, and how a node makes sure it has it before it creates a participant.
//
// Debian's libddsc 0.10.2 is built with iceoryx 2.0. With Domain/SharedMemory enabled
// (CycloneXml), a reader or writer uses iceoryx for the peers on the same machine (same
// iceoryx locator) when its type is fixed-size OR its sertype can serialize into a chunk (the
// default one of 0.10 can: so variable-size types qualify too), and its QoS is keep-last,
// volatile or transient-local (durability-service depth at most iceoryx's publisher history,
// 16), automatic liveliness, no deadline, ignore-local none and at most one non-wildcard
// partition (dds_shm_compatible_qos_and_topic); every other endpoint, and every peer on another
// machine, stays on UDP. For BRIDS (qos_profiles.hpp) that is every topic but brids/pose with
// runtime.pose_deadline_s > 0: iceoryx's introspection (iox-introspection-client --port) of a
// lockstep run lists publishers and subscribers of brids/pose, frame, action, episode,
// episode_stats, qtable, qtable_merged, episode_record, estop and operator, all SUBSCRIBED. So
// the Q-tables and statistics do NOT stay on the network path, and RouDi's pools must hold
// them (kRouDiPools). Readers need a depth that covers a burst (ShmReaderDepth, below): with it
// the lockstep run equals the in-process run (tests/integration/shm); tests/bench/README.md
// "2026-12-24 (h-shm)" has the figures.
//
// Cyclone's iceoryx runtime registers with RouDi, iceoryx's one daemon per machine; without one
// iceoryx 2.0 waits 60 s ("RouDi not found - waiting ...") and then aborts the process
// (measured: SIGABRT after 60.1 s). So the node runtime calls RequireRouDi first and fails in
// a fraction of a second with one line naming the setting. brids_launch starts RouDi itself
// (deploy/launcher/README.md "Shared memory"), with RouDiConfigToml's small mempool.
#pragma once

#include <chrono>
#include <string>
#include <string_view>

#include "idl/config/brids_config.pb.h"
#include "idl/config/config_loader.hpp"

namespace brids::dds {

// SharedMemory/LogLevel of the generated XML: iceoryx's own log, warnings and errors only.
inline constexpr std::string_view kIceoryxLogLevel = "warn";

// Where iceoryx 2.0's RouDi listens (its unix datagram socket: IOX_UDS_SOCKET_PATH_PREFIX +
// "roudi", fixed when iceoryx is built). One per machine.
inline constexpr std::string_view kRouDiSocket = "/tmp/roudi";

// True when a RouDi is listening on kRouDiSocket now (a connect, no registration: a stale
// socket file of a killed RouDi is not one).
bool RouDiRunning();

// Returns once RouDiRunning(), polling until 'wait' has passed; then throws std::runtime_error
// "runtime.network.shared_memory is true but no iceoryx RouDi runs on this machine ...".
void RequireRouDi(std::chrono::milliseconds wait);

// Cyclone 0.10 gives a reader's iceoryx subscriber a queue as deep as the reader's keep-last
// depth, for all instances together: a writer that writes several instances at once (the
// simulator's N+1 poses of a frame) or several writers at once (N learners' actions) overflow a
// depth-1 queue, and iceoryx drops all but the newest chunk (measured with a C probe of this
// libddsc: poses of entities 1, 2, 3, 100 written together 20 times, a depth-1 reader got
// 6-13 of each robot's and all 20 of the insect's; depth 4: all 20 of each). That was the
// lockstep stall (tests/bench/README.md "2026-12-24 (h-shm)"). So with shared memory the node
// runtime gives every reader at least this depth: episode.agents + 4 (every learner's sample
// of one burst, the insect's, spares), at least 32, at most 256 (iceoryx 2.0's queue limit).
// Writers keep as many (every entity of one topic in a participant must give the topic the
// same QoS). Transient-local profiles (kControl, kLatched) are held to kShmLatchedDepth on
// both sides: deeper, a writer's durability-service depth exceeds iceoryx's publisher history
// and it leaves iceoryx while its readers stay on it, and Cyclone 0.10 then sends them nothing
// (seen: every statistics and Q-table sample lost). So a burst of more than 16 learners'
// statistics or tables at one reader of one machine overflows its queue: shared memory is for
// deployments of at most 12 learners per machine (config::kMaxSharedMemoryLearnersPerMachine,
// refused at load beyond).
int ShmReaderDepth(const config::Config& config);
inline constexpr int kShmLatchedDepth = 16;
static_assert(config::kMaxSharedMemoryLearnersPerMachine + 4 == kShmLatchedDepth,
              "the load check's learner limit leaves 4 spares in the latched queues");

// A RouDi configuration (TOML, iox-roudi -c) sized for BRIDS's samples: every topic whose
// QoS allows it goes over iceoryx, variable-size ones too (Cyclone 0.10's default sertype can
// serialize into a chunk), so the pools go from a Pose (64 bytes) to a Q-table sum of the
// default 640 x 8 table (~123 KB) and beyond: kRouDiPools, ~30 MiB in all instead of the
// ~250 MiB of iceoryx's example. A sample larger than the largest chunk is fatal for iceoryx
// (the writing process aborts: "Could not find a fitting mempool"). RouDi's management
// segment (~63 MiB) is fixed when iceoryx is built.
struct RouDiPool {
  unsigned chunk_bytes;
  unsigned count;
};
inline constexpr RouDiPool kRouDiPools[] = {
    {512, 4096}, {16 * 1024, 256}, {128 * 1024, 64}, {512 * 1024, 16}, {2 * 1024 * 1024, 4}};
std::string RouDiConfigToml();

// The line RouDi prints on stdout once it accepts clients.
inline constexpr std::string_view kRouDiReadyLine = "RouDi is ready for clients";

}  // namespace brids::dds
