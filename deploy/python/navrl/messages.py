"""Shapes and integrity checks of decoded navrl messages (common/messages/experience_layout.h,
weights_codec.cpp). The tensor layout is documented once, in idl/experience_chunk.idl:

  obs            [T][B][obs_dim]   o_t = [ s (13, raw) | z (64, VAE mu) ]
  action         [T][B][act_dim]   sampled a_t before clipping to [-1, 1]
  action_mean    [T][B][act_dim]   Gaussian mean mu(o_t)
  action_log_std [act_dim]         the policy version's log sigma
  log_prob       [T][B]            log pi_behaviour(a_t | o_t)
  value          [T][B]            V_behaviour(o_t), un-normalised
  reward         [T][B]            r_t after a_t
  terminated     [T][B] (uint8)    1: ended at t by collision or out of bounds
  truncated      [T][B] (uint8)    1: ended at t by timeout
  last_obs       [B][obs_dim]      o_T, for GAE
  last_value     [B]               V_behaviour(o_T)
  rnn_state      [B][rnn_units]    ExperienceChunkV2: a GRU policy's state at the chunk start
                                   (empty for the MLP policy; absent from ExperienceChunk);
                                   [2][B][rnn_units] in the mirror layout (obs_dim 141): h,
                                   then h_m, the state on the mirror images
"""

import hashlib
import struct
import zlib

import numpy as np

MIRROR_CHUNK_OBS_DIM = 141  # [ s | z | z_m ], a run with the mirror loss (ppo.mirror_coef)

CHUNK_TENSORS = ("obs", "action", "action_mean", "action_log_std", "log_prob", "value", "reward",
                 "terminated", "truncated", "last_obs", "last_value")


class LayoutError(ValueError):
    """A decoded message's arrays disagree with its declared shape or checksum."""


def chunk_tensor_names(chunk):
    """CHUNK_TENSORS, and rnn_state for an ExperienceChunkV2."""
    return CHUNK_TENSORS + (("rnn_state",) if "rnn_state" in chunk else ())


def chunk_shapes(chunk):
    """{tensor: shape} that the chunk's T, B, obs_dim, act_dim (and rnn_units) declare."""
    t, b = chunk["num_steps"], chunk["num_envs"]
    o, a = chunk["obs_dim"], chunk["act_dim"]
    shapes = {
        "obs": (t, b, o), "action": (t, b, a), "action_mean": (t, b, a), "action_log_std": (a,),
        "log_prob": (t, b), "value": (t, b), "reward": (t, b), "terminated": (t, b),
        "truncated": (t, b), "last_obs": (b, o), "last_value": (b,),
    }
    if "rnn_state" in chunk:
        h = chunk["rnn_units"]
        shapes["rnn_state"] = (2, b, h) if o == MIRROR_CHUNK_OBS_DIM else (b, h)
    return shapes


def chunk_checksum(chunk):
    """CRC-32 (zlib) over the tensors' bytes in IDL order, as navrl's chunk_checksum."""
    crc = 0
    for name in chunk_tensor_names(chunk):
        a = chunk[name]
        crc = zlib.crc32(a.astype(a.dtype.newbyteorder("<"), copy=False).tobytes(), crc)
    return crc


def check_chunk(chunk):
    """"" when the chunk is well formed (sizes, finite floats, 0/1 flags, checksum), else
    the reason, like navrl's check_chunk (which drops such chunks)."""
    dims = [chunk[k] for k in ("num_steps", "num_envs", "obs_dim", "act_dim")]
    if 0 in dims:
        return "zero dimension (T={}, B={}, obs_dim={}, act_dim={})".format(*dims)
    shapes = chunk_shapes(chunk)
    for name in chunk_tensor_names(chunk):
        want = int(np.prod(shapes[name]))
        if chunk[name].size != want:
            return f"{name} has {chunk[name].size} elements, expected {want} {list(shapes[name])}"
    for name in chunk_tensor_names(chunk):
        if chunk[name].dtype == np.float32 and not np.isfinite(chunk[name]).all():
            return f"{name} has non-finite values"
    for name in ("terminated", "truncated"):
        if (chunk[name] > 1).any():
            return f"{name} has values other than 0 and 1"
    if chunk_checksum(chunk) != chunk["checksum"]:
        return "checksum mismatch (corrupted payload)"
    return ""


def chunk_tensors(chunk):
    """{tensor: numpy array} reshaped to the IDL layout; LayoutError if a size disagrees."""
    out = {}
    for name, shape in chunk_shapes(chunk).items():
        a = chunk[name]
        if a.size != int(np.prod(shape)):
            raise LayoutError(
                f"ExperienceChunk {chunk['actor_id']}/{chunk['sequence_number']}: {name} has "
                f"{a.size} elements, expected {list(shape)} (T={chunk['num_steps']}, "
                f"B={chunk['num_envs']}, obs_dim={chunk['obs_dim']}, act_dim={chunk['act_dim']})"
            )
        out[name] = a.reshape(shape)
    return out


def check_depth_frame(frame):
    """"" when width * height matches the data, max_range_mm > 0 and the CRC matches."""
    want = frame["width"] * frame["height"]
    if want == 0:
        return "zero image size"
    if frame["depth_mm"].size != want:
        return f"depth_mm has {frame['depth_mm'].size} elements, expected {want}"
    if frame["max_range_mm"] == 0:
        return "max_range_mm is 0"
    if zlib.crc32(frame["depth_mm"].astype("<u2").tobytes()) != frame["checksum"]:
        return "checksum mismatch (corrupted payload)"
    return ""


def depth_image(frame):
    """[H, W] uint16 depth in millimetres, row 0 at the top (idl/depth_frame.idl)."""
    reason = check_depth_frame(frame)
    if reason:
        raise LayoutError(f"DepthFrame {frame['actor_id']}/{frame['sequence_number']}: {reason}")
    return frame["depth_mm"].reshape(frame["height"], frame["width"])


def normalized_depth(frame):
    """[1, 1, H, W] float32 depth_mm / max_range_mm: the encoder's input (DESIGN.md §4)."""
    image = depth_image(frame).astype(np.float32) / np.float32(frame["max_range_mm"])
    return image[None, None]


def weights_digest(w):
    """SHA-256 of a Weights sample's other fields, as navrl's weights_digest."""

    def string(s):
        raw = s.encode("utf-8")
        return struct.pack("<Q", len(raw)) + raw

    h = hashlib.sha256()
    h.update(string(w["run_id"]))
    h.update(struct.pack("<I", ("POLICY", "ENCODER").index(w["kind"])))
    h.update(struct.pack("<Q", w["version"]))
    h.update(string(w["architecture"]))
    h.update(struct.pack("<QQQ", w["stamp_ns"], w["blob_size"], len(w["blob"])))
    h.update(w["blob"])
    guid, epoch = w.get("learner_guid") or "", w.get("learner_epoch") or 0
    if guid or epoch:  # weights from before the learner identity hash without it
        h.update(string(guid))
        h.update(struct.pack("<Q", epoch))
    return h.digest()


def check_weights(w):
    """"" when blob_size matches the blob and the SHA-256 matches, else the reason."""
    if w["blob_size"] != len(w["blob"]):
        return f"blob_size {w['blob_size']} but the blob has {len(w['blob'])} bytes"
    if weights_digest(w) != w["sha256"]:
        return "weights SHA-256 mismatch (corrupted or tampered)"
    return ""
