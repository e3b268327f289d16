"""navrl.cdr against hand-assembled XCDR1 bytes, and its behaviour on every truncation."""

import struct
import unittest

import numpy as np

import support  # noqa: F401  (puts deploy/python on sys.path)
from navrl import cdr, messages

HEADER = b"\x00\x01\x00\x00"  # CDR little-endian, no options


def control_v1():
    """A Control of the first IDL version (6 fields), offsets relative to the body:
    0 run_id len 4 | 4 "run\\0" | 8 sequence_number u64 | 16 stamp_ns u64 | 24 command u32
    | 28 curriculum_level u32 | 32 target_actor i32 | 36 end."""
    return HEADER + struct.pack("<I4sQQIIi", 4, b"run\0", 7, 123456789, 2, 3, -1)


def control_now():
    """The current Control: v1 then 36 sync_chunks u32 | 40 policy_version u64 (aligned 8)
    | 48 review_fraction f32 | 52 learner_guid len 3 | 56 "ab\\0" | 59 5 padding bytes |
    64 learner_epoch u64 | 72 end."""
    tail = struct.pack("<IQfI3s5xQ", 2, 11, 0.25, 3, b"ab\0", 99)
    return control_v1() + tail


class KnownBytes(unittest.TestCase):
    def test_old_control_decodes_with_the_appended_fields_missing(self):
        c = cdr.decode("navrl::msg::Control", control_v1())
        self.assertEqual(c["run_id"], "run")
        self.assertEqual(c["sequence_number"], 7)
        self.assertEqual(c["stamp_ns"], 123456789)
        self.assertEqual(c["command"], "STOP")  # enum value 2
        self.assertEqual(c["curriculum_level"], 3)
        self.assertEqual(c["target_actor"], -1)
        for appended in ("sync_chunks", "policy_version", "review_fraction", "learner_guid",
                         "learner_epoch"):
            self.assertIsNone(c[appended], appended)

    def test_current_control_aligns_64_bit_fields_to_8_from_the_body_start(self):
        c = cdr.decode("Control", control_now())
        self.assertEqual(
            (c["sync_chunks"], c["policy_version"], c["review_fraction"], c["learner_guid"],
             c["learner_epoch"]),
            (2, 11, 0.25, "ab", 99),
        )

    def test_encode_writes_the_same_bytes(self):
        c = cdr.decode("Control", control_now())
        self.assertEqual(cdr.encode("Control", c), control_now())
        self.assertEqual(cdr.encode("Control", c, fields=6), control_v1())

    def test_sample_ending_in_padding_before_an_appended_field_is_an_older_sample(self):
        c = cdr.decode("Control", control_now()[: 4 + 60])  # guid + 1 of 5 padding bytes
        self.assertEqual(c["learner_guid"], "ab")
        self.assertIsNone(c["learner_epoch"])

    def test_sample_cut_inside_a_string_names_the_field(self):
        with self.assertRaisesRegex(cdr.CdrError, r"Control\.learner_guid: truncated sample"):
            cdr.decode("Control", control_now()[: 4 + 58])

    def test_sample_cut_inside_a_trailing_u64_names_the_field(self):
        with self.assertRaisesRegex(cdr.CdrError, r"Control\.learner_epoch: truncated sample: "
                                    r"needs 8 bytes at body offset 64, 2 left"):
            cdr.decode("Control", control_now()[: 4 + 66])

    def test_sample_ending_before_a_first_version_field_is_truncated(self):
        with self.assertRaisesRegex(cdr.CdrError, r"before field 'target_actor'"):
            cdr.decode("Control", control_v1()[: 4 + 32])

    def test_bad_headers_enums_and_types_are_refused_with_what_was_expected(self):
        with self.assertRaisesRegex(cdr.CdrError, r"expected 00 01 \(CDR little-endian\)"):
            cdr.decode("Control", b"\x00\x07\x00\x00" + control_v1()[4:])
        with self.assertRaisesRegex(cdr.CdrError, "too short for the 4-byte encapsulation"):
            cdr.decode("Control", b"\x00\x01")
        bad_enum = bytearray(control_v1())
        bad_enum[4 + 24] = 9
        with self.assertRaisesRegex(cdr.CdrError, r"Control\.command: enum value 9, expected "
                                    r"0\.\.\.2 \(RUN, PAUSE, STOP\)"):
            cdr.decode("Control", bytes(bad_enum))
        with self.assertRaisesRegex(cdr.CdrError, "unknown message type 'Odometry'"):
            cdr.decode("Odometry", control_v1())

    def test_big_endian_samples_decode_too(self):
        be = b"\x00\x00\x00\x00" + struct.pack(">I4sQQIIi", 4, b"run\0", 7, 123456789, 2, 3, -1)
        self.assertEqual(cdr.decode("Control", be), cdr.decode("Control", control_v1()))


def sample_chunk(T=2, B=3):
    """A sealed ExperienceChunk with distinct values in every tensor."""
    shape = {"num_steps": T, "num_envs": B, "obs_dim": 77, "act_dim": 3}
    rng = np.random.default_rng(1)
    c = {"run_id": "r1", "actor_id": 4, "sequence_number": 9, "policy_version": 5,
         "encoder_version": 2, "curriculum_level": 1, "stamp_ns": 42, **shape}
    for name, dims in messages.chunk_shapes(c).items():
        n = int(np.prod(dims))
        c[name] = (rng.integers(0, 2, n).astype(np.uint8) if name in ("terminated", "truncated")
                   else rng.standard_normal(n).astype(np.float32))
    c["checksum"] = messages.chunk_checksum(c)
    c["depth_frames"] = 6
    return c


class EveryType(unittest.TestCase):
    def test_chunk_round_trips_with_its_layout_and_checksum(self):
        c = sample_chunk()
        d = cdr.decode("ExperienceChunk", cdr.encode("ExperienceChunk", c))
        self.assertEqual(messages.check_chunk(d), "")
        t = messages.chunk_tensors(d)
        self.assertEqual(t["obs"].shape, (2, 3, 77))
        self.assertEqual(t["last_obs"].shape, (3, 77))
        np.testing.assert_array_equal(t["reward"].ravel(), c["reward"])
        self.assertEqual(d["depth_frames"], 6)
        d["reward"][0] += 1  # one flipped value: the CRC catches it
        self.assertEqual(messages.check_chunk(d), "checksum mismatch (corrupted payload)")

    def test_mirror_layout_chunk_carries_both_recurrent_states(self):
        # obs_dim 141 (ppo.mirror_coef) with a GRU: rnn_state is h, then h_m, [2][B][H].
        c = {"run_id": "r1", "actor_id": 4, "sequence_number": 9, "policy_version": 5,
             "encoder_version": 2, "curriculum_level": 1, "stamp_ns": 42, "num_steps": 2,
             "num_envs": 3, "obs_dim": messages.MIRROR_CHUNK_OBS_DIM, "act_dim": 3,
             "depth_frames": 0, "rnn_units": 4, "rnn_state": None}
        rng = np.random.default_rng(2)
        for name, dims in messages.chunk_shapes(c).items():
            n = int(np.prod(dims))
            c[name] = (np.zeros(n, np.uint8) if name in ("terminated", "truncated")
                       else rng.standard_normal(n).astype(np.float32))
        c["checksum"] = messages.chunk_checksum(c)
        d = cdr.decode("ExperienceChunkV2", cdr.encode("ExperienceChunkV2", c))
        self.assertEqual(messages.check_chunk(d), "")
        t = messages.chunk_tensors(d)
        self.assertEqual(t["rnn_state"].shape, (2, 3, 4))
        np.testing.assert_array_equal(t["rnn_state"][1].ravel(), c["rnn_state"][12:])
        d["rnn_state"] = d["rnn_state"][:12]  # h alone: the mirror stream's state is missing
        self.assertEqual(messages.check_chunk(d), "rnn_state has 12 elements, expected 24 [2, 3, 4]")

    def test_every_navrl_type_has_a_decoder(self):
        names = {t.split("::")[-1] for t in cdr.TYPES}
        self.assertEqual(names, {"ExperienceChunk", "ExperienceChunkV2", "EpisodeEnd",
                                 "ActorStatus", "Control", "Weights", "DepthFrame"})

    def test_every_cut_of_a_chunk_decodes_only_at_an_appended_field_boundary(self):
        # Exhaustive over the 2x3 chunk's ~2.9 kB: a cut either is an older sample (it ends
        # where depth_frames, the one appended field, would start) or raises CdrError;
        # never an exception of another kind, never a silently short tensor.
        full = cdr.encode("ExperienceChunk", sample_chunk())
        first_version = len(cdr.encode("ExperienceChunk", sample_chunk(), fields=23))
        decoded_at = []
        for n in range(len(full)):
            try:
                d = cdr.decode("ExperienceChunk", full[:n])
            except cdr.CdrError:
                continue
            decoded_at.append(n)
            self.assertIsNone(d["depth_frames"])
            self.assertEqual(messages.check_chunk(d), "")
        self.assertEqual(decoded_at, [first_version])

    def test_a_sequence_longer_than_the_sample_is_named(self):
        c = sample_chunk()
        c["obs"] = c["obs"][:1]
        raw = bytearray(cdr.encode("ExperienceChunk", c))
        at = raw.index(struct.pack("<I", 1) + c["obs"].tobytes())  # the obs count
        raw[at : at + 4] = struct.pack("<I", 10**6)
        with self.assertRaisesRegex(cdr.CdrError, r"ExperienceChunk\.obs: 1000000 x float need "
                                    r"4000000 bytes"):
            cdr.decode("ExperienceChunk", bytes(raw))


if __name__ == "__main__":
    unittest.main()
