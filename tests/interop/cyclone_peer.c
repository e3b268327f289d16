// A Cyclone DDS peer of a running navrl run, built with idlc from idl/ as shipped
// (idl/README.md: the types are @final, XCDR1, which Fast DDS 2.9 and Cyclone DDS share).
//
// It reads the run's episode ends, actor status and weights, checks every decoded field it
// can (run id, actor and env ids, enum ranges, lengths against declared sizes, the weights'
// SHA-256 recomputed as common/messages/weights_codec.cpp does), and, once it has seen
// both kinds of weights, writes three experience chunks for the learner's gate
// (learner/experience.h):
//   actor 90: for another run                  -> refused, reason wrong_run
//   actor 91: checksum broken after sealing    -> refused, reason malformed
//   actor 77: well formed, versions of the newest weights seen -> accepted
// The caller (interop_test.sh) checks the learner's log and metrics for those outcomes.
//
// usage: navrl_cyclone_peer --run-id ID --domain N --actors N --num-envs B --horizon T
//                           [--timeout-s S]
// Exit 0: everything seen and valid, chunks acknowledged; 1: a check failed or the
// deadline passed first (the reasons are printed); 2: bad arguments or DDS setup failed.
#define _POSIX_C_SOURCE 200809L  // clock_gettime under -std=c11

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <openssl/evp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zlib.h>

#include "actor_status.h"
#include "dds/dds.h"
#include "episode_end.h"
#include "experience_chunk.h"
#include "weights.h"

// Observation and action sizes of sim/observation_layout.h (idl/experience_chunk.idl).
enum { kObsDim = 77, kActDim = 3 };
// Actor ids of the injected chunks (the run's own actors are 0 .. actors-1).
enum { kWrongRunActor = 90, kCorruptActor = 91, kGoodActor = 77 };
// Envs of the injected chunks: not the actors' num_envs, so they are easy to tell apart.
enum { kChunkEnvs = 3 };
enum { kMaxActors = 64, kTakeBatch = 16 };
// What the peer waits for: heartbeats per actor (so their numbering is seen to increase)
// and episode ends.
enum { kWantHeartbeats = 3, kWantEpisodes = 2 };
// The goal is reached within this distance (idl/episode_end.idl) [m].
static const float kGoalRadius_m = 1.0f;

typedef struct {
  const char* run_id;
  int domain;
  int actors;
  int num_envs;
  int horizon;
  double timeout_s;
} Options;

typedef struct {
  int failures;
  // ActorStatus
  bool status_seen[kMaxActors];
  uint64_t status_sequence[kMaxActors];
  int heartbeats[kMaxActors];
  bool stepping[kMaxActors];  // env_steps_total > 0 seen
  int statuses;
  // EpisodeEnd
  int episodes;
  // Weights: newest valid version per kind (0: none yet)
  uint64_t policy_version, encoder_version;
  uint64_t policy_blob_bytes, encoder_blob_bytes;
  int weights;
} Seen;

static void fail(Seen* seen, const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  fprintf(stderr, "cyclone peer: FAIL ");
  vfprintf(stderr, fmt, args);
  fprintf(stderr, "\n");
  va_end(args);
  ++seen->failures;
}

static uint64_t steady_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (uint64_t)t.tv_sec * 1000000000u + (uint64_t)t.tv_nsec;
}

static bool parse_int(const char* text, long lo, long hi, int* out) {
  char* end = NULL;
  errno = 0;
  const long v = strtol(text, &end, 10);
  if (errno || end == text || *end || v < lo || v > hi) return false;
  *out = (int)v;
  return true;
}

static bool parse_options(int argc, char** argv, Options* o) {
  *o = (Options){NULL, -1, 0, 0, 0, 60.0};
  for (int i = 1; i + 1 < argc; i += 2) {
    const char *key = argv[i], *value = argv[i + 1];
    bool ok = true;
    if (!strcmp(key, "--run-id")) {
      o->run_id = value;
    } else if (!strcmp(key, "--domain")) {
      ok = parse_int(value, 0, 232, &o->domain);
    } else if (!strcmp(key, "--actors")) {
      ok = parse_int(value, 1, kMaxActors, &o->actors);
    } else if (!strcmp(key, "--num-envs")) {
      ok = parse_int(value, 1, 1024, &o->num_envs);
    } else if (!strcmp(key, "--horizon")) {
      ok = parse_int(value, 1, 4096, &o->horizon);
    } else if (!strcmp(key, "--timeout-s")) {
      int s = 0;
      ok = parse_int(value, 1, 3600, &s);
      o->timeout_s = s;
    } else {
      fprintf(stderr, "cyclone peer: unknown option '%s'\n", key);
      return false;
    }
    if (!ok) {
      fprintf(stderr, "cyclone peer: bad value '%s' for %s\n", value, key);
      return false;
    }
  }
  if (argc % 2 == 0 || !o->run_id || o->domain < 0 || !o->actors || !o->num_envs || !o->horizon) {
    fprintf(stderr,
            "usage: navrl_cyclone_peer --run-id ID --domain N(0-232) --actors N --num-envs B "
            "--horizon T [--timeout-s S]\n");
    return false;
  }
  return true;
}

// ---- reading -------------------------------------------------------------------------

static void check_status(const Options* o, Seen* seen, const navrl_msg_ActorStatus* s) {
  if (strcmp(s->run_id, o->run_id) != 0) {
    fail(seen, "actor status for run '%s', expected '%s'", s->run_id, o->run_id);
    return;
  }
  if (s->actor_id >= (uint32_t)o->actors) {
    fail(seen, "actor status of actor %" PRIu32 ", the run has %d", s->actor_id, o->actors);
    return;
  }
  const uint32_t a = s->actor_id;
  if (s->pid == 0 || s->hostname[0] == '\0' || s->state > navrl_msg_STOPPING ||
      s->num_envs != (uint32_t)o->num_envs || !isfinite(s->env_steps_per_s) ||
      s->env_steps_per_s < 0) {
    fail(seen,
         "actor %" PRIu32 " status: pid %" PRIu32 " host '%s' state %d num_envs %" PRIu32
         " (expected %d) env_steps_per_s %g",
         a, s->pid, s->hostname, (int)s->state, s->num_envs, o->num_envs, s->env_steps_per_s);
    return;
  }
  if (seen->status_seen[a] && s->sequence_number <= seen->status_sequence[a]) {
    fail(seen, "actor %" PRIu32 " heartbeat %" PRIu64 " after %" PRIu64 " (not increasing)", a,
         s->sequence_number, seen->status_sequence[a]);
  }
  seen->status_seen[a] = true;
  seen->status_sequence[a] = s->sequence_number;
  if (s->env_steps_total > 0) seen->stepping[a] = true;
  ++seen->heartbeats[a];
  ++seen->statuses;
}

static void check_episode(const Options* o, Seen* seen, const navrl_msg_EpisodeEnd* e) {
  if (strcmp(e->run_id, o->run_id) != 0) {
    fail(seen, "episode end for run '%s', expected '%s'", e->run_id, o->run_id);
    return;
  }
  const uint32_t n = e->trajectory_W._length;
  if (e->actor_id >= (uint32_t)o->actors || e->env_id >= (uint32_t)o->num_envs ||
      e->outcome > navrl_msg_OUT_OF_BOUNDS || e->length_steps == 0 ||
      (n != 0 && n != 3 * (e->length_steps + 1)) || !isfinite(e->episode_return) ||
      !isfinite(e->final_goal_distance_m) || e->final_goal_distance_m < 0 ||
      (e->goal_reached && e->outcome != navrl_msg_TIMEOUT)) {
    fail(seen,
         "episode end actor %" PRIu32 " env %" PRIu32 " outcome %d length %" PRIu32
         " trajectory %" PRIu32 " floats return %g distance %g goal_reached %d",
         e->actor_id, e->env_id, (int)e->outcome, e->length_steps, n, e->episode_return,
         e->final_goal_distance_m, (int)e->goal_reached);
    return;
  }
  for (uint32_t i = 0; i < n; ++i) {
    if (!isfinite(e->trajectory_W._buffer[i])) {
      fail(seen, "episode end actor %" PRIu32 ": trajectory_W[%" PRIu32 "] not finite", e->actor_id,
           i);
      return;
    }
  }
  if (e->goal_reached && e->final_goal_distance_m > kGoalRadius_m) {
    fail(seen, "episode end actor %" PRIu32 ": goal_reached at %g m", e->actor_id,
         e->final_goal_distance_m);
  }
  ++seen->episodes;
}

// common/messages/weights_codec.cpp, weights_digest(): strings as (uint64 length, bytes),
// the kind as uint32, integers little-endian, the learner only when the sample names one.
static void hash_u64(EVP_MD_CTX* h, uint64_t v) { EVP_DigestUpdate(h, &v, sizeof v); }
static void hash_string(EVP_MD_CTX* h, const char* s) {
  const size_t n = strlen(s);
  hash_u64(h, n);
  EVP_DigestUpdate(h, s, n);
}

static bool weights_digest(const navrl_msg_Weights* w, unsigned char out[32]) {
  EVP_MD_CTX* h = EVP_MD_CTX_new();
  if (!h || !EVP_DigestInit_ex(h, EVP_sha256(), NULL)) return false;
  const uint32_t kind = (uint32_t)w->kind;
  hash_string(h, w->run_id);
  EVP_DigestUpdate(h, &kind, sizeof kind);
  hash_u64(h, w->version);
  hash_string(h, w->architecture);
  hash_u64(h, w->stamp_ns);
  hash_u64(h, w->blob_size);
  hash_u64(h, w->blob._length);
  EVP_DigestUpdate(h, w->blob._buffer, w->blob._length);
  if (w->learner_guid[0] != '\0' || w->learner_epoch != 0) {
    hash_string(h, w->learner_guid);
    hash_u64(h, w->learner_epoch);
  }
  unsigned int size = 0;
  const bool ok = EVP_DigestFinal_ex(h, out, &size) && size == 32;
  EVP_MD_CTX_free(h);
  return ok;
}

static void check_weights(const Options* o, Seen* seen, const navrl_msg_Weights* w) {
  const char* kind = w->kind == navrl_msg_POLICY ? "policy" : "encoder";
  if (strcmp(w->run_id, o->run_id) != 0) {
    fail(seen, "weights for run '%s', expected '%s'", w->run_id, o->run_id);
    return;
  }
  if (w->kind > navrl_msg_ENCODER || w->version == 0 || w->architecture[0] == '\0' ||
      w->learner_guid[0] == '\0' || w->learner_epoch == 0) {
    fail(seen, "weights kind %d version %" PRIu64 " architecture '%s' learner '%s' epoch %" PRIu64,
         (int)w->kind, w->version, w->architecture, w->learner_guid, w->learner_epoch);
    return;
  }
  if (w->blob_size == 0 || w->blob_size != w->blob._length) {
    fail(seen, "%s weights v%" PRIu64 ": blob_size %" PRIu64 " but %" PRIu32 " blob bytes", kind,
         w->version, w->blob_size, w->blob._length);
    return;
  }
  unsigned char digest[32];
  if (!weights_digest(w, digest) || memcmp(digest, w->sha256, 32) != 0) {
    fail(seen, "%s weights v%" PRIu64 ": SHA-256 of the decoded fields differs from sha256", kind,
         w->version);
    return;
  }
  if (w->kind == navrl_msg_POLICY && w->version > seen->policy_version) {
    seen->policy_version = w->version;
    seen->policy_blob_bytes = w->blob_size;
  }
  if (w->kind == navrl_msg_ENCODER && w->version > seen->encoder_version) {
    seen->encoder_version = w->version;
    seen->encoder_blob_bytes = w->blob_size;
  }
  ++seen->weights;
}

// Takes every sample waiting in `reader` and hands the valid ones to `check`.
typedef void (*CheckFn)(const Options*, Seen*, const void*);
static void drain(dds_entity_t reader, CheckFn check, const Options* o, Seen* seen) {
  void* samples[kTakeBatch] = {NULL};
  dds_sample_info_t infos[kTakeBatch];
  for (;;) {
    samples[0] = NULL;  // loaned samples
    const dds_return_t n = dds_take(reader, samples, infos, kTakeBatch, kTakeBatch);
    if (n <= 0) return;
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data) check(o, seen, samples[i]);
    }
    dds_return_loan(reader, samples, n);
  }
}

static void check_status_fn(const Options* o, Seen* s, const void* m) { check_status(o, s, m); }
static void check_episode_fn(const Options* o, Seen* s, const void* m) { check_episode(o, s, m); }
static void check_weights_fn(const Options* o, Seen* s, const void* m) { check_weights(o, s, m); }

// ---- writing -------------------------------------------------------------------------

static bool alloc_floats(dds_sequence_float* s, uint32_t n) {
  s->_buffer = dds_sequence_float_allocbuf(n);
  s->_length = s->_maximum = n;
  s->_release = true;
  if (!s->_buffer) return false;
  for (uint32_t i = 0; i < n; ++i) s->_buffer[i] = 0.0f;
  return true;
}

static bool alloc_octets(dds_sequence_octet* s, uint32_t n) {
  s->_buffer = dds_sequence_octet_allocbuf(n);
  s->_length = s->_maximum = n;
  s->_release = true;
  if (!s->_buffer) return false;
  memset(s->_buffer, 0, n);
  return true;
}

static uLong crc_floats(uLong crc, const dds_sequence_float* s) {
  // zlib's crc32() returns 0 for a null buffer: an empty sequence leaves the CRC as it is.
  if (s->_length == 0) return crc;
  return crc32(crc, (const Bytef*)s->_buffer, s->_length * (uInt)sizeof(float));
}

// CRC-32 (zlib) over the tensors in IDL order (idl/experience_chunk.idl).
static uint32_t chunk_checksum(const navrl_msg_ExperienceChunkV2* c) {
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc_floats(crc, &c->obs);
  crc = crc_floats(crc, &c->action);
  crc = crc_floats(crc, &c->action_mean);
  crc = crc_floats(crc, &c->action_log_std);
  crc = crc_floats(crc, &c->log_prob);
  crc = crc_floats(crc, &c->value);
  crc = crc_floats(crc, &c->reward);
  crc = crc32(crc, c->terminated._buffer, c->terminated._length);
  crc = crc32(crc, c->truncated._buffer, c->truncated._length);
  crc = crc_floats(crc, &c->last_obs);
  crc = crc_floats(crc, &c->last_value);
  crc = crc_floats(crc, &c->rnn_state);  // empty: the learner runs the MLP policy
  return (uint32_t)crc;
}

// A sealed chunk of T = horizon steps of kChunkEnvs envs: zero observations and actions,
// a small reward, no episode ending (so it announces no episode ends or depth frames).
static bool make_chunk(navrl_msg_ExperienceChunkV2* c, const char* run_id, uint32_t actor,
                       const Options* o, const Seen* seen) {
  memset(c, 0, sizeof *c);
  const uint32_t T = (uint32_t)o->horizon, B = kChunkEnvs;
  c->run_id = dds_string_dup(run_id);
  c->actor_id = actor;
  c->policy_version = seen->policy_version;
  c->encoder_version = seen->encoder_version;
  c->stamp_ns = steady_ns();
  c->num_steps = T;
  c->num_envs = B;
  c->obs_dim = kObsDim;
  c->act_dim = kActDim;
  const bool ok = c->run_id && alloc_floats(&c->obs, T * B * kObsDim) &&
                  alloc_floats(&c->action, T * B * kActDim) &&
                  alloc_floats(&c->action_mean, T * B * kActDim) &&
                  alloc_floats(&c->action_log_std, kActDim) && alloc_floats(&c->log_prob, T * B) &&
                  alloc_floats(&c->value, T * B) && alloc_floats(&c->reward, T * B) &&
                  alloc_octets(&c->terminated, T * B) && alloc_octets(&c->truncated, T * B) &&
                  alloc_floats(&c->last_obs, B * kObsDim) && alloc_floats(&c->last_value, B);
  if (!ok) return false;
  for (uint32_t i = 0; i < T * B; ++i) c->reward._buffer[i] = 0.1f;
  c->checksum = chunk_checksum(c);
  return true;
}

static bool write_chunks(dds_entity_t writer, const Options* o, const Seen* seen) {
  char other_run[256];
  snprintf(other_run, sizeof other_run, "%s-other", o->run_id);
  navrl_msg_ExperienceChunkV2 c;
  struct {
    const char* run_id;
    uint32_t actor;
    bool corrupt;
  } const plan[] = {{other_run, kWrongRunActor, false},
                    {o->run_id, kCorruptActor, true},
                    {o->run_id, kGoodActor, false}};
  for (size_t i = 0; i < sizeof plan / sizeof plan[0]; ++i) {
    if (!make_chunk(&c, plan[i].run_id, plan[i].actor, o, seen)) {
      fprintf(stderr, "cyclone peer: out of memory building a chunk\n");
      return false;
    }
    if (plan[i].corrupt) c.obs._buffer[5] = 42.0f;  // after sealing: checksum mismatch
    const dds_return_t rc = dds_write(writer, &c);
    navrl_msg_ExperienceChunkV2_free(&c, DDS_FREE_CONTENTS);
    if (rc != DDS_RETCODE_OK) {
      fprintf(stderr, "cyclone peer: writing the chunk of actor %" PRIu32 " failed: %s\n",
              plan[i].actor, dds_strretcode(rc));
      return false;
    }
    printf("cyclone peer: wrote chunk of actor %" PRIu32 " (run '%s'%s), policy v%" PRIu64
           " encoder v%" PRIu64 ", T=%d B=%d\n",
           plan[i].actor, plan[i].run_id, plan[i].corrupt ? ", corrupted" : "",
           seen->policy_version, seen->encoder_version, o->horizon, kChunkEnvs);
  }
  const dds_return_t rc = dds_wait_for_acks(writer, DDS_SECS(10));
  if (rc != DDS_RETCODE_OK) {
    fprintf(stderr, "cyclone peer: the learner did not acknowledge the chunks: %s\n",
            dds_strretcode(rc));
    return false;
  }
  printf("cyclone peer: chunks acknowledged by the learner's reader\n");
  return true;
}

// ---- setup ---------------------------------------------------------------------------

typedef enum { kVolatileKeepAll, kVolatileKeepLast, kTransientLocalKeepLast } Contract;

// The delivery contract of common/dds/topics.cpp as Cyclone QoS.
static dds_qos_t* contract_qos(Contract contract) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_durability(q, contract == kTransientLocalKeepLast ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                             : DDS_DURABILITY_VOLATILE);
  if (contract == kVolatileKeepAll) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  }
  // What Fast DDS 2.9 speaks (and final types allow): XCDR1.
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return q;
}

static dds_entity_t make_topic(dds_entity_t participant, const dds_topic_descriptor_t* desc,
                               const char* run_id, const char* suffix) {
  char name[256];
  snprintf(name, sizeof name, "navrl/%s/%s", run_id, suffix);
  const dds_entity_t t = dds_create_topic(participant, desc, name, NULL, NULL);
  if (t < 0) fprintf(stderr, "cyclone peer: topic %s: %s\n", name, dds_strretcode(t));
  return t;
}

static dds_entity_t make_reader(dds_entity_t participant, dds_entity_t topic, Contract c) {
  if (topic < 0) return topic;
  dds_qos_t* q = contract_qos(c);
  const dds_entity_t r = dds_create_reader(participant, topic, q, NULL);
  dds_delete_qos(q);
  if (r < 0) {
    char name[256] = "";
    dds_get_name(topic, name, sizeof name);
    fprintf(stderr,
            "cyclone peer: reader of %s: %s (XCDR1 is refused for types that are not @final, "
            "see idl/README.md)\n",
            name, dds_strretcode(r));
  }
  return r;
}

static bool done(const Options* o, const Seen* seen, bool chunks_sent) {
  for (int a = 0; a < o->actors; ++a) {
    if (!seen->stepping[a] || seen->heartbeats[a] < kWantHeartbeats) return false;
  }
  return chunks_sent && seen->episodes >= kWantEpisodes && seen->policy_version > 0 &&
         seen->encoder_version > 0;
}

static void report_missing(const Options* o, Seen* seen, bool chunks_sent) {
  for (int a = 0; a < o->actors; ++a) {
    if (!seen->stepping[a] || seen->heartbeats[a] < kWantHeartbeats) {
      fail(seen, "actor %d: %d heartbeats (wanted %d), env steps > 0 %s", a, seen->heartbeats[a],
           kWantHeartbeats, seen->stepping[a] ? "seen" : "never seen");
    }
  }
  if (seen->episodes < kWantEpisodes) {
    fail(seen, "%d episode ends seen, wanted %d", seen->episodes, kWantEpisodes);
  }
  if (!seen->policy_version || !seen->encoder_version) {
    fail(seen, "weights seen: policy v%" PRIu64 ", encoder v%" PRIu64 " (0: none)",
         seen->policy_version, seen->encoder_version);
  }
  if (!chunks_sent) fail(seen, "the experience chunks were not written");
}

int main(int argc, char** argv) {
  Options o;
  if (!parse_options(argc, argv, &o)) return 2;
  setvbuf(stdout, NULL, _IOLBF, 0);

  const dds_entity_t participant = dds_create_participant((dds_domainid_t)o.domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "cyclone peer: cannot create a participant on domain %d: %s\n", o.domain,
            dds_strretcode(participant));
    return 2;
  }
  const dds_entity_t status = make_reader(
      participant, make_topic(participant, &navrl_msg_ActorStatus_desc, o.run_id, "actor_status"),
      kVolatileKeepLast);
  const dds_entity_t episodes = make_reader(
      participant, make_topic(participant, &navrl_msg_EpisodeEnd_desc, o.run_id, "episode_end"),
      kVolatileKeepAll);
  const dds_entity_t weights = make_reader(
      participant, make_topic(participant, &navrl_msg_Weights_desc, o.run_id, "weights"),
      kTransientLocalKeepLast);
  const dds_entity_t experience_topic =
      make_topic(participant, &navrl_msg_ExperienceChunkV2_desc, o.run_id, "experience");
  dds_entity_t experience = experience_topic;
  if (experience_topic >= 0) {
    dds_qos_t* q = contract_qos(kVolatileKeepAll);
    experience = dds_create_writer(participant, experience_topic, q, NULL);
    dds_delete_qos(q);
    if (experience < 0) {
      fprintf(stderr, "cyclone peer: experience writer: %s\n", dds_strretcode(experience));
    }
  }
  if (status < 0 || episodes < 0 || weights < 0 || experience < 0) {
    dds_delete(participant);
    return 2;
  }

  Seen seen;
  memset(&seen, 0, sizeof seen);
  bool chunks_sent = false;
  const uint64_t deadline = steady_ns() + (uint64_t)(o.timeout_s * 1e9);
  while (!done(&o, &seen, chunks_sent) && steady_ns() < deadline) {
    dds_sleepfor(DDS_MSECS(50));
    drain(status, check_status_fn, &o, &seen);
    drain(episodes, check_episode_fn, &o, &seen);
    drain(weights, check_weights_fn, &o, &seen);
    dds_publication_matched_status_t matched;
    if (!chunks_sent && seen.policy_version && seen.encoder_version &&
        dds_get_publication_matched_status(experience, &matched) == DDS_RETCODE_OK &&
        matched.current_count > 0) {
      if (!write_chunks(experience, &o, &seen)) ++seen.failures;
      chunks_sent = true;
    }
  }
  if (!done(&o, &seen, chunks_sent)) report_missing(&o, &seen, chunks_sent);
  printf("cyclone peer: %d heartbeats, %d episode ends, %d weights (policy v%" PRIu64 " %" PRIu64
         " bytes, encoder v%" PRIu64 " %" PRIu64 " bytes), %d failures\n",
         seen.statuses, seen.episodes, seen.weights, seen.policy_version, seen.policy_blob_bytes,
         seen.encoder_version, seen.encoder_blob_bytes, seen.failures);
  dds_delete(participant);
  return seen.failures == 0 ? 0 : 1;
}
