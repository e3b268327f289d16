"""navrl.log on hand-written logs in navrl's layout (no binary needed): iteration order,
counts, the experience helper, and clear errors for files that are not navrl logs and for
samples that do not decode."""

import os
import sqlite3
import tempfile
import unittest

import numpy as np

import support  # noqa: F401  (puts deploy/python on sys.path)
import navrl
from navrl import cdr
from test_cdr import control_now, sample_chunk

# The tables of common/log/experience_log.cpp (kSchema), indexes left out.
SCHEMA = """
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
                      metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                    serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
                    type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                      timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE TABLE navrl_index(message_id INTEGER PRIMARY KEY, actor_id INTEGER NOT NULL,
                         policy_version INTEGER NOT NULL, encoder_version INTEGER NOT NULL,
                         sequence_number INTEGER NOT NULL);
INSERT INTO schema VALUES (4, 'navrl');
INSERT INTO metadata VALUES (1, 1, 'navrl_log: 1\nrun_id: "t"\nseed: 3\n');
INSERT INTO topics VALUES (1, 'navrl/t/experience', 'navrl::msg::ExperienceChunk', 'cdr', '', '');
INSERT INTO topics VALUES (2, 'navrl/t/control', 'navrl::msg::Control', 'cdr', '', '');
INSERT INTO topics VALUES (3, 'navrl/t/depth', 'navrl::msg::DepthFrame', 'cdr', '', '');
"""


def chunk(seq, actor=0):
    c = sample_chunk(T=2, B=3)
    c.update(sequence_number=seq, actor_id=actor, policy_version=10 + seq)
    c["reward"] = np.full(6, float(seq), np.float32)  # tells the chunks apart
    c["checksum"] = navrl.messages.chunk_checksum(c)
    return cdr.encode("ExperienceChunk", c)


class HandWrittenLog(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.dir.name, "t.db3")
        db = sqlite3.connect(self.path)
        db.executescript(SCHEMA)
        # Chunk 1 arrives before chunk 0 (timestamps 100 < 200): experience() orders by
        # sequence number, messages() by timestamp.
        rows = [(1, 1, 200, chunk(0)), (2, 1, 100, chunk(1)), (3, 2, 150, control_now())]
        db.executemany("INSERT INTO messages VALUES (?, ?, ?, ?)", rows)
        db.executemany("INSERT INTO navrl_index VALUES (?, 0, 0, 0, 0)", [(r[0],) for r in rows])
        db.commit()
        db.close()

    def tearDown(self):
        self.dir.cleanup()

    def add_message(self, mid, topic, data):
        db = sqlite3.connect(self.path)
        db.execute("INSERT INTO messages VALUES (?, ?, 300, ?)", (mid, topic, data))
        db.execute("INSERT INTO navrl_index VALUES (?, 0, 0, 0, 0)", (mid,))
        db.commit()
        db.close()

    def test_topics_counts_and_timestamp_order(self):
        with navrl.log.open(self.path) as log:
            self.assertEqual([t.suffix for t in log.topics], ["experience", "control", "depth"])
            self.assertEqual(log.counts(), {"experience": 2, "control": 1, "depth": 0})
            self.assertEqual([m.id for m in log.messages()], [2, 3, 1])
            self.assertEqual([m.id for m in log.messages("experience")], [2, 1])
            self.assertEqual(log.metadata["seed"], 3)
            control = next(log.messages("control")).value
            self.assertEqual(control["learner_guid"], "ab")
            with self.assertRaisesRegex(navrl.LogError, r"no topic 'weights' \(topics: "
                                        "experience, control, depth\\)"):
                list(log.messages("weights"))

    def test_experience_stacks_chunks_in_sequence_order(self):
        with navrl.log.open(self.path) as log:
            run = log.experience()
        self.assertEqual(run.obs.shape, (4, 3, 77))  # 2 chunks x T=2, B=3
        self.assertEqual(run.reward[:, 0].tolist(), [0.0, 0.0, 1.0, 1.0])
        self.assertEqual(run.policy_version.tolist(), [10, 10, 11, 11])
        self.assertEqual(run.sequence_numbers.tolist(), [0, 1])
        self.assertEqual(run.terminated.dtype, np.bool_)

    def test_a_truncated_sample_names_the_message_topic_and_field(self):
        self.add_message(4, 2, control_now()[:-3])  # cut inside learner_epoch
        with navrl.log.open(self.path) as log:
            with self.assertRaisesRegex(cdr.CdrError, r"t\.db3: message 4 on navrl/t/control: "
                                        r"navrl::msg::Control\.learner_epoch: truncated"):
                list(log.messages("control"))
            self.assertEqual(len(list(log.messages("control", decode=False))), 2)

    def test_a_chunk_with_a_bad_checksum_is_refused_by_experience(self):
        bad = bytearray(chunk(2))
        bad[200] ^= 1  # inside obs
        self.add_message(4, 1, bytes(bad))
        with navrl.log.open(self.path) as log:
            with self.assertRaisesRegex(navrl.messages.LayoutError, "message 4: chunk checksum "
                                        "mismatch"):
                log.experience()
            self.assertEqual(log.experience(check=False).obs.shape, (6, 3, 77))

    def test_files_that_are_not_navrl_logs(self):
        with self.assertRaisesRegex(navrl.LogError, r"no file '.*/missing\.db3'"):
            navrl.log.open(os.path.join(self.dir.name, "missing.db3"))
        text = os.path.join(self.dir.name, "config.yaml")
        with open(text, "w") as f:
            f.write("run: {seed: 1}\n")
        with self.assertRaisesRegex(navrl.LogError, "is not an SQLite file"):
            navrl.log.open(text)
        other = os.path.join(self.dir.name, "other.db3")
        sqlite3.connect(other).executescript("CREATE TABLE schema(x); CREATE TABLE metadata(x);")
        with self.assertRaisesRegex(navrl.LogError, "has no table 'topics' \\(expected the "
                                    "rosbag2 sqlite3 layout of navrl record\\)"):
            navrl.log.open(other)


if __name__ == "__main__":
    unittest.main()
