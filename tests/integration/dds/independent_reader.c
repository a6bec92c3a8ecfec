/* An independent DDS reader: plain C, the Cyclone C API and the idlc-generated types of
 * idl/wire/brids.idl only (no BRIDS code, its own hand-written Cyclone XML).
 *
 *   independent_reader DOMAIN K [TIMEOUT_S]
 *
 * Subscribes to every BRIDS topic and waits until each has delivered one valid sample that
 * matches the pattern brids_dds_probe --publish-all K writes (fields derived from K;
 * sequences of length K+3 with element i = (K*1000+i)*scale). Prints one line per topic;
 * exits 0 when all matched, 1 on a mismatch or timeout (naming the topics), 2 on usage.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "idl/wire/brids.h"
#include "tests/integration/dds/loopback_xml.h"

enum { N_TOPICS = 12 };

static int k;
static double d;
static char text[32];

static int near(double a, double b) { return fabs(a - b) < 1e-9; }

static int ramp_double(const dds_sequence_double* s, double scale) {
  if (s->_length != (uint32_t)(k + 3)) return 0;
  for (uint32_t i = 0; i < s->_length; ++i)
    if (!near(s->_buffer[i], (k * 1000 + (int)i) * scale)) return 0;
  return 1;
}
static int ramp_int32(const dds_sequence_int32* s) {
  if (s->_length != (uint32_t)(k + 3)) return 0;
  for (uint32_t i = 0; i < s->_length; ++i)
    if (s->_buffer[i] != k * 1000 + (int32_t)i) return 0;
  return 1;
}
static int ramp_uint32(const dds_sequence_uint32* s) {
  if (s->_length != (uint32_t)(k + 3)) return 0;
  for (uint32_t i = 0; i < s->_length; ++i)
    if (s->_buffer[i] != (uint32_t)(k * 1000) + i) return 0;
  return 1;
}

static int check(int topic, const void* p) {
  const uint32_t ku = (uint32_t)k;
  switch (topic) {
    case 0: {
      const brids_wire_Pose* s = p;
      return s->entity_id == k && s->kind == brids_wire_ENTITY_ROBOT && near(s->x_mm, d) &&
             near(s->y_mm, -d) && near(s->theta_rad, 0.25) && s->frame == ku &&
             s->source == brids_wire_SOURCE_SIM;
    }
    case 1: {
      const brids_wire_Frame* s = p;
      return s->episode == ku && s->number == ku + 1 && s->entity_count == 4 && s->terminated &&
             !s->truncated;
    }
    case 2: {
      const brids_wire_Pose* s = p;
      return s->entity_id == brids_wire_INSECT_ENTITY_ID && s->kind == brids_wire_ENTITY_INSECT &&
             near(s->y_mm, d);
    }
    case 3: {
      const brids_wire_Action* s = p;
      return s->agent_id == k && s->action_index == k % 8 && near(s->target_y_mm, 2 * d) &&
             s->actuators.odor_pump_1 && !s->actuators.odor_pump_2 && s->actuators.vibration;
    }
    case 4: {
      const brids_wire_EStop* s = p;
      return s->source_id == k && s->engaged && s->reason && strcmp(s->reason, text) == 0;
    }
    case 5: {
      const brids_wire_EpisodeControl* s = p;
      return s->episode == ku && s->phase == brids_wire_PHASE_END && s->seed == 1000u + ku &&
             s->strategy && strcmp(s->strategy, text) == 0;
    }
    case 6: {
      const brids_wire_OperatorCommand* s = p;
      return s->command == brids_wire_CMD_ABORT_EPISODE && s->source_id == k;
    }
    case 7: {
      const brids_wire_EpisodeStats* s = p;
      return s->agent_id == k && s->iterations == 500 && near(s->avg_reward, d) &&
             near(s->negative_reward_sum, -d);
    }
    case 8: {
      const brids_wire_QTable* s = p;
      return s->agent_id == k && s->n_states == ku && s->n_actions == 3 &&
             ramp_double(&s->values, 0.5) && ramp_uint32(&s->visits);
    }
    case 9: {
      const brids_wire_MergedQTable* s = p;
      return s->target_agent_id == k && s->strategy && strcmp(s->strategy, text) == 0 &&
             ramp_int32(&s->source_ids) && ramp_double(&s->weights, 0.25) &&
             ramp_double(&s->values, -1.0);
    }
    case 10: {
      const brids_wire_EpisodeRecord* s = p;
      return s->episode == ku && s->arrived && s->arrival_frame == ku * 10 &&
             ramp_int32(&s->live_agent_ids) && s->scores._length == 2 &&
             s->scores._buffer[1].agent_id == k + 1 && near(s->scores._buffer[1].weight, 0.75) &&
             s->seed == 7;
    }
    case 11: {
      const brids_wire_Telemetry* s = p;
      return s->robot_id == k && s->link_state == brids_wire_LINK_UP && s->proximity[7] == 7 &&
             s->left_steps == -k;
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s DOMAIN K [TIMEOUT_S]\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  k = atoi(argv[2]);
  d = k + 0.5;
  snprintf(text, sizeof text, "brids-%d", k);
  const double timeout_s = argc > 3 ? atof(argv[3]) : 20.0;

  const char* names[N_TOPICS] = {"brids/pose",          "brids/frame",          "brids/truth",
                                 "brids/action",        "brids/estop",          "brids/episode",
                                 "brids/operator",      "brids/episode_stats",  "brids/qtable",
                                 "brids/qtable_merged", "brids/episode_record", "brids/telemetry"};
  const dds_topic_descriptor_t* types[N_TOPICS] = {&brids_wire_Pose_desc,
                                                   &brids_wire_Frame_desc,
                                                   &brids_wire_Pose_desc,
                                                   &brids_wire_Action_desc,
                                                   &brids_wire_EStop_desc,
                                                   &brids_wire_EpisodeControl_desc,
                                                   &brids_wire_OperatorCommand_desc,
                                                   &brids_wire_EpisodeStats_desc,
                                                   &brids_wire_QTable_desc,
                                                   &brids_wire_MergedQTable_desc,
                                                   &brids_wire_EpisodeRecord_desc,
                                                   &brids_wire_Telemetry_desc};

  if (dds_create_domain(domain, kLoopbackXml) < 0) {
    fprintf(stderr, "independent_reader: cannot create domain %d\n", (int)domain);
    return 1;
  }
  const dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  const dds_entity_t waitset = dds_create_waitset(participant);
  dds_entity_t readers[N_TOPICS];
  int done[N_TOPICS] = {0};
  for (int t = 0; t < N_TOPICS; ++t) {
    dds_qos_t* qos = dds_create_qos();
    if (t == 11) {
      dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
    } else {
      dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    }
    if (t == 4 || t == 5 || (t >= 7 && t <= 10)) {
      dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    }
    if (t == 3) dds_qset_ownership(qos, DDS_OWNERSHIP_EXCLUSIVE);
    const dds_entity_t topic = dds_create_topic(participant, types[t], names[t], NULL, NULL);
    readers[t] = dds_create_reader(participant, topic, qos, NULL);
    dds_delete_qos(qos);
    if (topic < 0 || readers[t] < 0) {
      fprintf(stderr, "independent_reader: cannot subscribe to %s\n", names[t]);
      return 1;
    }
    dds_waitset_attach(waitset, dds_create_readcondition(readers[t], DDS_ANY_STATE), t);
  }

  const dds_time_t end = dds_time() + (dds_duration_t)(timeout_s * 1e9);
  int remaining = N_TOPICS, bad = 0;
  while (remaining > 0 && dds_time() < end) {
    dds_waitset_wait_until(waitset, NULL, 0, end);
    for (int t = 0; t < N_TOPICS; ++t) {
      void* samples[8] = {NULL};
      dds_sample_info_t infos[8];
      const int n = dds_take(readers[t], samples, infos, 8, 8); /* loaned */
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data || done[t]) continue;
        if (check(t, samples[i])) {
          done[t] = 1;
          --remaining;
          printf("OK %s\n", names[t]);
        } else {
          printf("MISMATCH %s\n", names[t]);
          bad = 1;
        }
      }
      if (n > 0) dds_return_loan(readers[t], samples, n);
    }
    if (bad) break;
  }
  for (int t = 0; t < N_TOPICS; ++t)
    if (!done[t]) printf("MISSING %s\n", names[t]);
  fflush(stdout);
  dds_delete(participant);
  return (remaining == 0 && !bad) ? 0 : 1;
}
