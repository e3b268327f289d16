"""A short real run recorded by navrl (`navrl train --record`), read back with navrl.log:
every message decodes, the decoded fields agree with navrl's own side index
(`navrl log export`) message by message and with `navrl log info --json` on every key, the
payload checksums and weight digests hold, and the recorded policy weights reproduce the
action means and values the actor put in its chunks."""

import csv
import json
import os
import shutil
import tempfile
import unittest

import numpy as np
import torch

import support
import navrl
from navrl import messages, nets

# A tiny sync run as tests/integration/record_replay_test.cpp uses: 4 envs, 64 steps per
# iteration (2 chunks of 8 steps), a VAE round every 2 iterations so encoder weights and depth
# frames are in the log too. ~7 s on the 2-core machine.
ITERATIONS = 4
CONFIG = """run: {{run_id: {run_id}, seed: 3}}
ppo: {{mode: sync, steps_per_iteration: 64, minibatch: 32, mini_epochs: 2}}
actor: {{num_envs: 4, depth_every: 8, heartbeat_ms: 200}}
learner: {{vae_every: 2, vae_batch: 4, vae_steps: 1, reservoir_frames: 64, checkpoint_every: 2}}
train: {{max_iterations: {iterations}}}
"""


def index_of(suffix, m):
    """(actor_id, policy_version, encoder_version, sequence_number) of a decoded message, as
    navrl's recorder indexes it (common/log/recorder.cpp); -1 where the type has none."""
    if suffix == "weights":
        v = m["version"]
        return (-1, v, -1, -1) if m["kind"] == "POLICY" else (-1, -1, v, -1)
    if suffix == "control":
        return (-1, m["policy_version"], -1, m["sequence_number"])
    seq = m["episode_index"] if suffix == "episode_end" else m["sequence_number"]
    return (m["actor_id"], m["policy_version"], m["encoder_version"], seq)


class RecordedRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="navrl_pylog_")
        config = os.path.join(cls.dir, "config.yaml")
        with open(config, "w") as f:
            f.write(CONFIG.format(run_id=f"pylog-{os.getpid()}", iterations=ITERATIONS))
        run = os.path.join(cls.dir, "run")
        support.navrl("train", "--config", config, "--run-dir", run, "--actors", "1", "--record",
                      timeout=150)
        cls.db = os.path.join(run, "experience.db3")
        with open(os.path.join(run, "summary.json")) as f:
            cls.run_summary = json.load(f)
        info_json = os.path.join(cls.dir, "info.json")
        support.navrl("log", "info", cls.db, "--json", info_json)
        with open(info_json) as f:
            cls.info = json.load(f)
        index_csv = os.path.join(cls.dir, "index.csv")
        support.navrl("log", "export", cls.db, "-o", index_csv)
        with open(index_csv, newline="") as f:
            cls.index = {int(r["id"]): r for r in csv.DictReader(f)}
        cls.log = navrl.log.open(cls.db)
        cls.decoded = list(cls.log.messages())  # every message of every topic

    @classmethod
    def tearDownClass(cls):
        cls.log.close()
        shutil.rmtree(cls.dir, ignore_errors=True)

    def by_topic(self, suffix):
        return [m for m in self.decoded if m.topic.suffix == suffix]

    def test_every_message_agrees_with_navrls_index(self):
        self.assertEqual(sorted(m.id for m in self.decoded), sorted(self.index))
        for m in self.decoded:
            row = self.index[m.id]
            want = (row["topic"], int(row["timestamp_ns"]), int(row["bytes"]),
                    tuple(int(row[k]) for k in ("actor_id", "policy_version", "encoder_version",
                                                "sequence_number")))
            got = (m.topic.suffix, m.timestamp_ns, len(m.data), index_of(m.topic.suffix, m.value))
            self.assertEqual(got, want, f"message {m.id}")

    def test_decoded_counts_agree_with_log_info_on_every_key(self):
        stamps = [m.timestamp_ns for m in self.decoded]
        indexed = [index_of(m.topic.suffix, m.value) for m in self.decoded]
        versions = [i[1] for i in indexed if i[1] != -1]
        got = {
            "messages": len(self.decoded),
            "file_bytes": os.path.getsize(self.db),
            "span_s": (max(stamps) - min(stamps)) / 1e9,
            "actors": len({i[0] for i in indexed if i[0] >= 0}),
            "min_policy_version": min(versions),
            "max_policy_version": max(versions),
        }
        for t in self.log.topics:
            got["messages_" + t.suffix] = len(self.by_topic(t.suffix))
        # Every key navrl reports is compared: a new one fails here until it is derived.
        self.assertEqual(set(got), set(self.info))
        for key, value in self.info.items():
            # navrl's JSON writer prints 10 significant digits (util/json.cpp): only span_s
            # is not an integer, and it agrees to that precision.
            self.assertLessEqual(abs(got[key] - value), 1e-9 * max(1.0, abs(value)), key)
        self.assertEqual(self.log.summary(), got)  # the table-based summary agrees as well
        for suffix in ("experience", "depth", "weights", "episode_end", "actor_status",
                       "control"):
            self.assertGreater(got["messages_" + suffix], 0, suffix)  # every type exercised

    def test_payload_checksums_and_weight_digests_hold(self):
        for m in self.by_topic("experience"):
            self.assertEqual(messages.check_chunk(m.value), "", f"chunk message {m.id}")
        for m in self.by_topic("depth"):
            self.assertEqual(messages.check_depth_frame(m.value), "", f"depth message {m.id}")
        for m in self.by_topic("weights"):
            self.assertEqual(messages.check_weights(m.value), "", f"weights message {m.id}")

    def test_steps_episodes_and_frames_agree_with_the_learner(self):
        chunks = [m.value for m in self.by_topic("experience")]
        # Sync mode: iteration k trains on the chunks of one policy version. The actor may
        # already send chunks of the version after the last update before STOP reaches it;
        # the recorder keeps them but no iteration used them.
        versions = sorted({c["policy_version"] for c in chunks})
        trained = set(versions[: self.run_summary["iterations"]])
        self.assertLessEqual(len(versions) - len(trained), 1, versions)
        steps = sum(c["num_steps"] * c["num_envs"] for c in chunks
                    if c["policy_version"] in trained)
        self.assertEqual(steps, self.run_summary["env_steps"])
        ends = [m.value for m in self.by_topic("episode_end")]
        self.assertEqual(len([e for e in ends if e["policy_version"] in trained]),
                         self.run_summary["episodes"])
        self.assertEqual(sum(c["depth_frames"] for c in chunks), len(self.by_topic("depth")))
        run = self.log.experience()
        T = sum(c["num_steps"] for c in chunks)
        self.assertEqual(run.obs.shape, (T, 4, nets.OBS_DIM))
        self.assertEqual(run.reward.shape, (T, 4))
        self.assertEqual(run.action.shape, (T, 4, nets.ACTION_DIM))
        self.assertEqual(list(run.sequence_numbers), list(range(len(chunks))))
        # Every episode end is a terminated or truncated step of the actor's experience.
        self.assertEqual(int(run.terminated.sum() + run.truncated.sum()),
                         len(self.by_topic("episode_end")))

    def test_recorded_policies_reproduce_the_actors_action_means_and_values(self):
        policies = {m.value["version"]: nets.policy_from_blob(m.value["blob"])
                    for m in self.by_topic("weights") if m.value["kind"] == "POLICY"}
        compared = 0
        for m in self.by_topic("experience"):
            c = messages.chunk_tensors(m.value)
            policy = policies[m.value["policy_version"]]
            with torch.no_grad():
                out = policy(torch.from_numpy(c["obs"].reshape(-1, nets.OBS_DIM)))
            # The actor ran batches of 4 envs, this runs 32 rows at once: GEMM blocking may
            # differ in the last bits, so 1e-5 (absolute for the means ~1, relative for the
            # values, which are in the hundreds where float32's spacing is ~3e-5).
            np.testing.assert_allclose(out.mean.numpy().reshape(c["action_mean"].shape),
                                       c["action_mean"], rtol=0, atol=1e-5)
            np.testing.assert_allclose(out.value.numpy().reshape(c["value"].shape), c["value"],
                                       rtol=1e-5, atol=1e-5)
            np.testing.assert_array_equal(out.log_std.numpy(), c["action_log_std"])
            compared += 1
        self.assertEqual(compared, len(self.by_topic("experience")))

    def test_recorded_encoders_load(self):
        encoders = [m.value for m in self.by_topic("weights") if m.value["kind"] == "ENCODER"]
        self.assertTrue(encoders)
        for w in encoders:
            self.assertEqual(nets.encoder_from_blob(w["blob"]).architecture, w["architecture"])
        frame = self.by_topic("depth")[0].value
        with torch.no_grad():
            mu = nets.encoder_from_blob(encoders[-1]["blob"]).mu(
                torch.from_numpy(messages.normalized_depth(frame)))
        self.assertEqual(mu.shape, (1, nets.LATENT_DIM))
        self.assertTrue(torch.isfinite(mu).all())


if __name__ == "__main__":
    unittest.main()
