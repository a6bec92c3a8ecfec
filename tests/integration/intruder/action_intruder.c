/* A participant that is not an agent writing brids/action: plain C, the Cyclone C API and the
 * idlc-generated types of idl/wire/brids.idl only (no BRIDS code, its own Cyclone XML).
 *
 *   action_intruder DOMAIN STRENGTH SILENT_S [TIMEOUT_S]
 *
 * Waits for a brids/frame sample of a running lockstep run, then writes, from one unlabelled
 * brids/action writer with exclusive ownership strength STRENGTH, an action for agents 1..3
 * for that very frame (valid content: a learner's first action index, a target inside the
 * arena), stays silent for SILENT_S seconds and leaves (deletes its participant), all while
 * the run goes on. Prints "intruder wrote episode E frame F" once written. Exits 0 when it
 * wrote, 1 when no frame came within TIMEOUT_S (default 60) or a DDS call failed, 2 on usage.
 */
#include <stdio.h>
#include <stdlib.h>

#include "dds/dds.h"
#include "idl/wire/brids.h"
#include "tests/integration/dds/loopback_xml.h"

static int fail(const char* what, dds_return_t rc) {
  fprintf(stderr, "action_intruder: %s: %s\n", what, dds_strretcode(rc));
  return 1;
}

int main(int argc, char** argv) {
  if (argc < 4 || argc > 5) {
    fprintf(stderr, "usage: action_intruder DOMAIN STRENGTH SILENT_S [TIMEOUT_S]\n");
    return 2;
  }
  const dds_domainid_t domain_id = (dds_domainid_t)atoi(argv[1]);
  const int32_t strength = (int32_t)atoi(argv[2]);
  const double silent_s = atof(argv[3]);
  const double timeout_s = argc == 5 ? atof(argv[4]) : 60.0;

  const dds_entity_t domain = dds_create_domain(domain_id, kLoopbackXml);
  if (domain < 0) return fail("dds_create_domain", domain);
  const dds_entity_t participant = dds_create_participant(domain_id, NULL, NULL);
  if (participant < 0) return fail("dds_create_participant", participant);

  /* brids/frame as the project's readers take it: reliable, keep-last 1, volatile. */
  dds_qos_t* fq = dds_create_qos();
  dds_qset_reliability(fq, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(fq, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t frame_topic =
      dds_create_topic(participant, &brids_wire_Frame_desc, "brids/frame", NULL, NULL);
  const dds_entity_t frames = dds_create_reader(participant, frame_topic, fq, NULL);
  dds_delete_qos(fq);
  if (frames < 0) return fail("dds_create_reader(brids/frame)", frames);

  /* brids/action: reliable, keep-last 1, volatile, exclusive ownership with STRENGTH, and an
   * automatic liveliness lease short enough for the simulator's reader (1 s) to match. */
  dds_qos_t* aq = dds_create_qos();
  dds_qset_reliability(aq, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(aq, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_liveliness(aq, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(500));
  dds_qset_ownership(aq, DDS_OWNERSHIP_EXCLUSIVE);
  dds_qset_ownership_strength(aq, strength);
  const dds_entity_t action_topic =
      dds_create_topic(participant, &brids_wire_Action_desc, "brids/action", NULL, NULL);
  const dds_entity_t actions = dds_create_writer(participant, action_topic, aq, NULL);
  dds_delete_qos(aq);
  if (actions < 0) return fail("dds_create_writer(brids/action)", actions);

  /* Wait for a frame (polling, with the deadline). */
  const dds_time_t deadline = dds_time() + (dds_duration_t)(timeout_s * 1e9);
  brids_wire_Frame frame;
  int have = 0;
  while (!have && dds_time() < deadline) {
    void* samples[1] = {&frame};
    dds_sample_info_t info;
    const dds_return_t n = dds_take(frames, samples, &info, 1, 1);
    if (n < 0) return fail("dds_take(brids/frame)", n);
    if (n == 1 && info.valid_data && frame.episode >= 1) {
      have = 1;
    } else {
      dds_sleepfor(DDS_MSECS(2));
    }
  }
  if (!have) {
    fprintf(stderr, "action_intruder: no brids/frame within %.0f s\n", timeout_s);
    return 1;
  }
  for (int32_t agent = 1; agent <= 3; ++agent) {
    brids_wire_Action a = {0};
    a.agent_id = agent;
    a.episode = frame.episode;
    a.frame = frame.number;
    a.action_index = 0;
    a.target_x_mm = 600.0 + 100.0 * agent;
    a.target_y_mm = 700.0;
    a.stamp_ns = dds_time();
    const dds_return_t rc = dds_write(actions, &a);
    if (rc < 0) return fail("dds_write(brids/action)", rc);
  }
  printf("intruder wrote episode %u frame %u\n", frame.episode, frame.number);
  fflush(stdout);
  dds_sleepfor((dds_duration_t)(silent_s * 1e9));
  dds_delete(domain);
  printf("intruder left\n");
  return 0;
}
