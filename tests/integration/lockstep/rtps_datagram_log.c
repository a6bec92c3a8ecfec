/* Independent test equipment: an LD_PRELOAD library that logs, for every UDP datagram a process
 * receives (recvmsg, recvfrom, recv), which RTPS writers' samples it carried. It knows the RTPS
 * wire format only (OMG DDSI-RTPS 2.x, section 8.3 and 9.4), nothing of BRIDS or Cyclone.
 *
 * Set BRIDS_RTPS_LOG_DIR=DIR: each process writes DIR/<comm>.<pid>.log with lines
 *   P <writer guid> <topic>    a SEDP publication announcement (DATA of the builtin
 *                              publications writer, entity 0x000003c2): a writer and its topic
 *   D <n> <guid> ... <guid>    a datagram carrying n DATA / DATA_FRAG submessages of user
 *                              writers, each writer's GUID (the RTPS header's prefix + writerId)
 * GUIDs are 32 hex digits. Without the variable it only passes the calls through. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

enum { kData = 0x15, kDataFrag = 0x16, kMaxLine = 8192 };
static const unsigned char kSedpPublicationsWriter[4] = {0x00, 0x00, 0x03, 0xc2};

static pthread_once_t once = PTHREAD_ONCE_INIT;
static int log_fd = -1;

static void OpenLog(void) {
  const char* dir = getenv("BRIDS_RTPS_LOG_DIR");
  if (dir == NULL || dir[0] == '\0') return;
  char comm[64] = "unknown";
  FILE* f = fopen("/proc/self/comm", "r");
  if (f != NULL) {
    if (fgets(comm, sizeof comm, f) != NULL) comm[strcspn(comm, "\n")] = '\0';
    fclose(f);
  }
  char path[4096];
  snprintf(path, sizeof path, "%s/%s.%d.log", dir, comm, (int)getpid());
  log_fd = open(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
}

static uint16_t U16(const unsigned char* p, int little) {
  return little ? (uint16_t)(p[0] | (p[1] << 8)) : (uint16_t)((p[0] << 8) | p[1]);
}

static void Hex(char* out, const unsigned char* prefix, const unsigned char* entity) {
  static const char digits[] = "0123456789abcdef";
  for (int i = 0; i < 16; ++i) {
    const unsigned char b = i < 12 ? prefix[i] : entity[i - 12];
    out[2 * i] = digits[b >> 4];
    out[2 * i + 1] = digits[b & 15];
  }
  out[32] = '\0';
}

/* A parameter list (little or big endian) from p to end: the position after PID_SENTINEL, or
 * NULL if it runs past the end. Calls 'each' (when set) for every parameter. */
static const unsigned char* Parameters(const unsigned char* p, const unsigned char* end,
                                       int little,
                                       void (*each)(uint16_t, const unsigned char*, uint16_t,
                                                    int, void*),
                                       void* arg) {
  while (p + 4 <= end) {
    const uint16_t pid = U16(p, little), len = U16(p + 2, little);
    p += 4;
    if (pid == 0x0001) return p; /* PID_SENTINEL */
    if (p + len > end) return NULL;
    if (each != NULL) each(pid, p, len, little, arg);
    p += len;
  }
  return NULL;
}

struct Announcement {
  char topic[256];
  unsigned char guid[16];
  int has_topic, has_guid;
};

static void Announced(uint16_t pid, const unsigned char* v, uint16_t len, int little, void* arg) {
  struct Announcement* a = arg;
  if (pid == 0x0005 && len >= 4) { /* PID_TOPIC_NAME: CDR string */
    uint32_t n = little ? (uint32_t)(v[0] | v[1] << 8 | v[2] << 16 | (uint32_t)v[3] << 24)
                        : (uint32_t)((uint32_t)v[0] << 24 | v[1] << 16 | v[2] << 8 | v[3]);
    if (n == 0 || n > (uint32_t)len - 4 || n > sizeof a->topic) return;
    memcpy(a->topic, v + 4, n);
    a->topic[n - 1] = '\0';
    a->has_topic = 1;
  } else if (pid == 0x005a && len >= 16) { /* PID_ENDPOINT_GUID */
    memcpy(a->guid, v, 16);
    a->has_guid = 1;
  }
}

static void Log(const unsigned char* msg, size_t size) {
  if (size < 20 || memcmp(msg, "RTPS", 4) != 0) return;
  const unsigned char* prefix = msg + 8;
  char line[kMaxLine];
  char data[kMaxLine];
  size_t used = 0;
  int count = 0;
  const unsigned char* p = msg + 20;
  const unsigned char* end = msg + size;
  while (p + 4 <= end) {
    const unsigned char id = p[0], flags = p[1];
    const int little = flags & 1;
    const uint16_t length = U16(p + 2, little);
    const unsigned char* body = p + 4;
    const unsigned char* next = length == 0 ? end : body + length;
    if (next > end) break;
    if ((id == kData || id == kDataFrag) && body + 20 <= next) {
      const unsigned char* writer = body + 8; /* extraFlags, octetsToInlineQos, readerId */
      if (memcmp(writer, kSedpPublicationsWriter, 4) == 0 && id == kData) {
        const unsigned char* payload = body + 4 + U16(body + 2, little);
        if ((flags & 0x02) && payload <= next) payload = Parameters(payload, next, little, NULL, NULL);
        if (payload != NULL && (flags & 0x04) && payload + 4 <= next) {
          const int pl_little = payload[1] == 0x03; /* PL_CDR_LE */
          struct Announcement a = {0};
          Parameters(payload + 4, next, pl_little, Announced, &a);
          if (a.has_topic && a.has_guid) {
            char guid[33];
            Hex(guid, a.guid, a.guid + 12);
            const int n = snprintf(line, sizeof line, "P %s %s\n", guid, a.topic);
            if (n > 0 && n < (int)sizeof line) (void)!write(log_fd, line, (size_t)n);
          }
        }
      } else if ((writer[3] & 0xc0) == 0 && used + 34 < sizeof data) { /* a user entity */
        Hex(data + used + 1, prefix, writer);
        data[used] = ' ';
        used += 33;
        ++count;
      }
    }
    p = next;
  }
  if (count == 0) return;
  data[used] = '\0';
  const int n = snprintf(line, sizeof line, "D %d%s\n", count, data);
  if (n > 0 && n < (int)sizeof line) (void)!write(log_fd, line, (size_t)n);
}

static void LogIov(const struct msghdr* m, ssize_t got) {
  pthread_once(&once, OpenLog);
  if (log_fd < 0 || got <= 0) return;
  static __thread unsigned char buffer[65536];
  size_t at = 0;
  for (size_t i = 0; i < m->msg_iovlen && at < (size_t)got; ++i) {
    size_t take = m->msg_iov[i].iov_len;
    if (take > (size_t)got - at) take = (size_t)got - at;
    if (at + take > sizeof buffer) take = sizeof buffer - at;
    memcpy(buffer + at, m->msg_iov[i].iov_base, take);
    at += take;
  }
  Log(buffer, at);
}

ssize_t recvmsg(int fd, struct msghdr* m, int flags) {
  static ssize_t (*real)(int, struct msghdr*, int);
  if (real == NULL) real = (ssize_t(*)(int, struct msghdr*, int))dlsym(RTLD_NEXT, "recvmsg");
  const ssize_t got = real(fd, m, flags);
  LogIov(m, got);
  return got;
}

ssize_t recvfrom(int fd, void* buf, size_t len, int flags, struct sockaddr* from,
                 socklen_t* fromlen) {
  static ssize_t (*real)(int, void*, size_t, int, struct sockaddr*, socklen_t*);
  if (real == NULL) {
    real = (ssize_t(*)(int, void*, size_t, int, struct sockaddr*, socklen_t*))dlsym(RTLD_NEXT,
                                                                                    "recvfrom");
  }
  const ssize_t got = real(fd, buf, len, flags, from, fromlen);
  struct iovec v = {buf, len};
  struct msghdr m = {.msg_iov = &v, .msg_iovlen = 1};
  LogIov(&m, got);
  return got;
}
