"""navrl experience logs (common/log/experience_log.h), read-only.

A log is one SQLite file in the rosbag2 sqlite3 layout that `navrl record` and
`navrl train --record` write:

  topics(id, name, type, serialization_format='cdr', ...)   name: navrl/<run_id>/<suffix>
  messages(id, topic_id, timestamp, data)                    timestamp: receive time [ns
                                                             since the Unix epoch]; data: CDR
  metadata(id, metadata_version, metadata)                   YAML text: navrl, run, split
  navrl_index(message_id, actor_id, policy_version, encoder_version, sequence_number)

    with navrl.log.open("run/experience.db3") as log:
        log.counts()                                  # {"experience": 8, "depth": 32, ...}
        for m in log.messages("episode_end"):         # decoded, in timestamp order
            print(m.timestamp_ns, m.value["outcome"])
        run = log.experience()                        # numpy arrays of one actor's steps
"""

import builtins
import os
import sqlite3
from typing import NamedTuple

import numpy as np
import yaml

from . import cdr, messages

_TABLES = ("schema", "metadata", "topics", "messages", "navrl_index")


class LogError(ValueError):
    """A file is missing, not SQLite, or not a navrl experience log."""


class Topic(NamedTuple):
    id: int
    name: str  # navrl/<run_id>/<suffix>
    type: str  # IDL type, e.g. navrl::msg::ExperienceChunk
    suffix: str  # experience, depth, weights, episode_end, actor_status, control


class Message(NamedTuple):
    id: int
    topic: Topic
    timestamp_ns: int
    data: bytes  # CDR as on the wire
    value: dict  # cdr.decode() of data; None when iterated with decode=False


class Experience(NamedTuple):
    """One actor's chunks in sequence order, concatenated along time (S = sum of T):"""

    actor_id: int
    obs: np.ndarray  # [S, B, 77] o_t = [ state (13, raw) | latent (64) ]
    action: np.ndarray  # [S, B, 3] sampled, before clipping
    action_mean: np.ndarray  # [S, B, 3]
    log_prob: np.ndarray  # [S, B]
    value: np.ndarray  # [S, B] un-normalised
    reward: np.ndarray  # [S, B]
    terminated: np.ndarray  # [S, B] bool
    truncated: np.ndarray  # [S, B] bool
    policy_version: np.ndarray  # [S] the version that acted at each step
    sequence_numbers: np.ndarray  # [chunks]; gaps mean chunks the recorder lost


def topic_suffix(name):
    """"navrl/run/experience" -> "experience"."""
    return name.rsplit("/", 1)[-1]


class Log:
    def __init__(self, path):
        self.path = str(path)
        if not os.path.exists(self.path):
            raise LogError(f"experience log: no file '{self.path}'")
        with builtins.open(self.path, "rb") as f:
            magic = f.read(16)
        if magic[:15] != b"SQLite format 3":
            raise LogError(
                f"experience log: '{self.path}' is not an SQLite file (expected a navrl log "
                f"written by navrl record)"
            )
        uri = "file:" + os.path.abspath(self.path) + "?mode=ro"
        try:
            self._db = sqlite3.connect(uri, uri=True)
            rows = self._db.execute("SELECT name FROM sqlite_master WHERE type='table'")
            have = {r[0] for r in rows}
        except sqlite3.Error as e:
            raise LogError(f"experience log: cannot open '{self.path}': {e}") from None
        for table in _TABLES:
            if table not in have:
                self._db.close()
                raise LogError(
                    f"experience log: '{self.path}' has no table '{table}' (expected the "
                    f"rosbag2 sqlite3 layout of navrl record)"
                )
        rows = self._db.execute("SELECT id, name, type FROM topics ORDER BY id").fetchall()
        self.topics = [Topic(i, n, t, topic_suffix(n)) for i, n, t in rows]
        self._by_id = {t.id: t for t in self.topics}

    def close(self):
        self._db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def metadata(self):
        """The metadata YAML as a dict (navrl_log, run_id, preset, seed, split_index)."""
        row = self._db.execute("SELECT metadata FROM metadata ORDER BY id LIMIT 1").fetchone()
        return (yaml.safe_load(row[0]) or {}) if row else {}

    def topic(self, suffix):
        for t in self.topics:
            if t.suffix == suffix:
                return t
        have = ", ".join(t.suffix for t in self.topics) or "none"
        raise LogError(f"experience log '{self.path}': no topic '{suffix}' (topics: {have})")

    def counts(self):
        """{topic suffix: messages}, every topic of the log (0 for empty ones)."""
        n = dict(self._db.execute("SELECT topic_id, count(*) FROM messages GROUP BY topic_id"))
        return {t.suffix: n.get(t.id, 0) for t in self.topics}

    def messages(self, *topics, decode=True):
        """Messages of the given topic suffixes (all if none), in timestamp order (ties by
        id), decoded with navrl.cdr unless decode=False. CdrError names the message id."""
        ids = [self.topic(s).id for s in topics] if topics else [t.id for t in self.topics]
        if not ids:
            return
        marks = ",".join("?" * len(ids))
        rows = self._db.execute(
            f"SELECT id, topic_id, timestamp, data FROM messages WHERE topic_id IN ({marks}) "
            "ORDER BY timestamp, id",
            ids,
        )
        for mid, tid, stamp, data in rows:
            topic = self._by_id[tid]
            value = None
            if decode:
                try:
                    value = cdr.decode(topic.type, data)
                except cdr.CdrError as e:
                    raise cdr.CdrError(f"{self.path}: message {mid} on {topic.name}: {e}") from None
            yield Message(mid, topic, stamp, bytes(data), value)

    def summary(self):
        """The keys of `navrl log info --json`, from the tables (nothing decoded)."""
        q = self._db.execute
        first, last = q("SELECT coalesce(min(timestamp), 0), coalesce(max(timestamp), 0) "
                        "FROM messages").fetchone()
        vmin, vmax = q("SELECT coalesce(min(nullif(policy_version, -1)), -1), "
                       "coalesce(max(policy_version), -1) FROM navrl_index").fetchone()
        actors = q("SELECT count(DISTINCT actor_id) FROM navrl_index WHERE actor_id >= 0")
        out = {
            "messages": sum(self.counts().values()),
            "file_bytes": os.path.getsize(self.path),
            "span_s": (last - first) / 1e9,
            "actors": actors.fetchone()[0],
            "min_policy_version": vmin,
            "max_policy_version": vmax,
        }
        out.update({"messages_" + s: n for s, n in self.counts().items()})
        return out

    def actors(self):
        """Actor ids that sent experience chunks."""
        t = self.topic("experience").id
        rows = self._db.execute(
            "SELECT DISTINCT i.actor_id FROM messages m JOIN navrl_index i ON i.message_id = m.id "
            "WHERE m.topic_id = ? ORDER BY i.actor_id",
            (t,),
        )
        return [r[0] for r in rows]

    def experience(self, actor_id=None, check=True):
        """Experience of one actor (the only one if actor_id is None). check=True refuses
        chunks that navrl's learner would drop (navrl.messages.check_chunk)."""
        actors = self.actors()
        if actor_id is None:
            if len(actors) != 1:
                raise LogError(
                    f"experience log '{self.path}': chunks of actors {actors}; pass actor_id"
                )
            actor_id = actors[0]
        chunks = []
        for m in self.messages("experience"):
            if m.value["actor_id"] != actor_id:
                continue
            if check:
                reason = messages.check_chunk(m.value)
                if reason:
                    raise messages.LayoutError(f"{self.path}: message {m.id}: chunk {reason}")
            chunks.append(m.value)
        if not chunks:
            raise LogError(f"experience log '{self.path}': no chunks of actor {actor_id}")
        chunks.sort(key=lambda c: c["sequence_number"])
        envs = {c["num_envs"] for c in chunks}
        if len(envs) != 1:
            raise LogError(f"actor {actor_id}: chunks of {sorted(envs)} envs cannot be stacked")
        tensors = [messages.chunk_tensors(c) for c in chunks]

        def cat(name):
            return np.concatenate([t[name] for t in tensors], 0)

        return Experience(
            actor_id=actor_id, obs=cat("obs"), action=cat("action"),
            action_mean=cat("action_mean"), log_prob=cat("log_prob"), value=cat("value"),
            reward=cat("reward"), terminated=cat("terminated").astype(bool),
            truncated=cat("truncated").astype(bool),
            policy_version=np.concatenate(
                [np.full(c["num_steps"], c["policy_version"], np.uint64) for c in chunks]),
            sequence_numbers=np.array([c["sequence_number"] for c in chunks], np.uint64),
        )


def open(path):  # noqa: A001 - navrl.log.open reads as intended
    """A Log of `path`; LogError naming the file if it is missing or not a navrl log."""
    return Log(path)
