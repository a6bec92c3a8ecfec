/* The web tests' independent DDS reader: plain C, the Cyclone C API and the idlc-generated
 * types of idl/wire/brids.idl only (no BRIDS code; the hand-written loopback XML of
 * tests/integration/dds/loopback_xml.h).
 *
 *   web_bus_reader poses DOMAIN OUT.jsonl SECONDS
 *       every valid brids/pose sample as one JSON line (entity_id, kind, episode, frame,
 *       x_mm, y_mm, theta_rad with 17 digits), flushed per line; prints "ready" once the
 *       reader exists; ends after SECONDS or on SIGTERM/SIGINT (exit 0).
 *   web_bus_reader estop DOMAIN SOURCE_ID SECONDS
 *       prints "ready", then waits for an engaged brids/estop sample of SOURCE_ID (transient
 *       local: one written before it joined counts): prints "engaged SOURCE_ID: REASON", exit 0;
 *       exit 1 after SECONDS without one.
 * Exit 2: bad command line.
 */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "idl/wire/brids.h"
#include "tests/integration/dds/loopback_xml.h"

static volatile sig_atomic_t stop = 0;
static void on_signal(int s) {
  (void)s;
  stop = 1;
}

static int fail(const char* what, dds_return_t rc) {
  fprintf(stderr, "web_bus_reader: %s: %s\n", what, dds_strretcode(rc));
  return 1;
}

static int usage(void) {
  fprintf(
      stderr,
      "usage: web_bus_reader poses DOMAIN OUT.jsonl SECONDS | estop DOMAIN SOURCE_ID SECONDS\n");
  return 2;
}

static dds_entity_t make_reader(dds_entity_t participant, const dds_topic_descriptor_t* type,
                                const char* name, int transient, int depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(q, transient ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  const dds_entity_t topic = dds_create_topic(participant, type, name, NULL, NULL);
  const dds_entity_t reader = topic < 0 ? topic : dds_create_reader(participant, topic, q, NULL);
  dds_delete_qos(q);
  return reader;
}

int main(int argc, char** argv) {
  if (argc != 5) return usage();
  const int poses = strcmp(argv[1], "poses") == 0;
  if (!poses && strcmp(argv[1], "estop") != 0) return usage();
  char* end = NULL;
  const long domain = strtol(argv[2], &end, 10);
  if (*end != '\0' || domain < 0 || domain > 232) return usage();
  const double seconds = strtod(argv[4], &end);
  if (*end != '\0' || !(seconds > 0 && seconds <= 600)) return usage();
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);

  const dds_entity_t dom = dds_create_domain((dds_domainid_t)domain, kLoopbackXml);
  if (dom < 0) return fail("dds_create_domain", dom);
  const dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) return fail("dds_create_participant", participant);
  const dds_time_t deadline = dds_time() + (dds_duration_t)(seconds * 1e9);

  if (poses) {
    FILE* out = fopen(argv[3], "w");
    if (out == NULL) {
      fprintf(stderr, "web_bus_reader: %s: cannot write\n", argv[3]);
      return 1;
    }
    const dds_entity_t reader =
        make_reader(participant, &brids_wire_Pose_desc, "brids/pose", 0, 1000);
    if (reader < 0) return fail("dds_create_reader(brids/pose)", reader);
    printf("ready\n");
    fflush(stdout);
    long count = 0;
    while (!stop && dds_time() < deadline) {
      void* samples[64] = {0};
      dds_sample_info_t infos[64];
      const dds_return_t n = dds_take(reader, samples, infos, 64, 64);
      if (n < 0) return fail("dds_take(brids/pose)", n);
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const brids_wire_Pose* p = samples[i];
        fprintf(out,
                "{\"entity_id\":%d,\"kind\":%d,\"episode\":%u,\"frame\":%u,\"x_mm\":%.17g,"
                "\"y_mm\":%.17g,\"theta_rad\":%.17g}\n",
                p->entity_id, (int)p->kind, p->episode, p->frame, p->x_mm, p->y_mm, p->theta_rad);
        ++count;
      }
      if (n > 0) dds_return_loan(reader, samples, n);
      fflush(out);
      if (n == 0) dds_sleepfor(DDS_MSECS(2));
    }
    fclose(out);
    fprintf(stderr, "web_bus_reader: %ld poses\n", count);
    dds_delete(dom);
    return 0;
  }

  const long source = strtol(argv[3], &end, 10);
  if (*end != '\0') return usage();
  const dds_entity_t reader =
      make_reader(participant, &brids_wire_EStop_desc, "brids/estop", 1, 16);
  if (reader < 0) return fail("dds_create_reader(brids/estop)", reader);
  printf("ready\n");
  fflush(stdout);
  while (!stop && dds_time() < deadline) {
    void* samples[16] = {0};
    dds_sample_info_t infos[16];
    const dds_return_t n = dds_take(reader, samples, infos, 16, 16);
    if (n < 0) return fail("dds_take(brids/estop)", n);
    int found = 0;
    for (int i = 0; i < n; ++i) {
      const brids_wire_EStop* e = samples[i];
      if (infos[i].valid_data && e->source_id == source && e->engaged) {
        printf("engaged %d: %s\n", e->source_id, e->reason);
        found = 1;
      }
    }
    if (n > 0) dds_return_loan(reader, samples, n);
    if (found) {
      fflush(stdout);
      dds_delete(dom);
      return 0;
    }
    dds_sleepfor(DDS_MSECS(10));
  }
  fprintf(stderr, "web_bus_reader: no engaged brids/estop of source %ld within %g s\n", source,
          seconds);
  dds_delete(dom);
  return 1;
}
