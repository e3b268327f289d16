"""Policy files and learner checkpoints (common/nets/policy_file.h), read-only.

Both are section containers (navrl.sections) with these sections:
  ppo         sections with "policy": the POLICY blob (beside it, in trainer state, "adam",
              "obs_stats", "lr", ... which are not needed to act)
  policy_vae  the VAE model blob (encoder + decoder) the policy was last trained with;
              checkpoints older than it have only "vae", a VaeTrainer checkpoint
              ([u64 steps][u64 model size][model blob][adam])
  config      the run's effective configuration (YAML)
  counters    (policy files) "key value" lines, values as C hexfloats or decimals
"""

import struct
from typing import NamedTuple

import yaml

from . import nets
from .sections import SectionsError, section, unpack_sections


class PolicyFile(NamedTuple):
    encoder: nets.VaeEncoder  # eval mode; .mu(depth) is the policy's latent
    policy: nets.PolicyNet  # eval mode
    config: dict  # the run's configuration, parsed YAML
    counters: dict  # {name: float}; empty for checkpoints


class PolicyFileError(ValueError):
    """A policy file or checkpoint is missing, truncated, corrupt or incomplete."""


def vae_model_blob(data, what):
    """The VAE model blob from a VaeTrainer checkpoint, or `data` if it is a model blob."""
    if data[:2] == b"PK":  # a zip archive: the blob itself
        return data
    if len(data) < 16:
        raise PolicyFileError(
            f"{what}: VAE section of {len(data)} bytes is neither a model blob nor a checkpoint"
        )
    (size,) = struct.unpack_from("<Q", data, 8)
    if size > len(data) - 16:
        raise PolicyFileError(f"{what}: VAE checkpoint is truncated (model part)")
    return data[16 : 16 + size]


def parse_counters(text):
    """{key: float} of "key value" lines (values as std::hexfloat writes them, or decimal)."""
    out = {}
    tokens = text.split()
    if len(tokens) % 2:
        raise PolicyFileError(f"counters: odd number of tokens ({len(tokens)}), expected pairs")
    for key, value in zip(tokens[0::2], tokens[1::2]):
        try:  # float.fromhex("10") is 16: only hex with its 0x prefix
            out[key] = float.fromhex(value) if "0x" in value.lower() else float(value)
        except ValueError:
            raise PolicyFileError(f"counters: '{key}' has value '{value}', expected a number")
    return out


def read_policy_sections(path):
    """(policy blob, VAE model blob, config YAML text, counters text or "") of a file."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise PolicyFileError(f"cannot read '{path}': {e.strerror}") from None
    try:
        s = unpack_sections(data, path)
        ppo = unpack_sections(section(s, "ppo", path), f"{path} (ppo)")
        policy = section(ppo, "policy", f"{path} (ppo)")
        if "policy_vae" in s:
            vae = s["policy_vae"]
        else:
            vae = vae_model_blob(section(s, "vae", path), path)
        config = section(s, "config", path).decode("utf-8")
    except SectionsError as e:
        raise PolicyFileError(str(e)) from None
    except UnicodeDecodeError:
        raise PolicyFileError(f"{path}: section 'config' is not UTF-8 text") from None
    counters = s["counters"].decode("utf-8", errors="replace") if "counters" in s else ""
    return policy, vae, config, counters


def load_policy_file(path):
    """PolicyFile(encoder, policy, config, counters) of a policy file or checkpoint.

    Raises PolicyFileError (truncated, corrupt, missing sections, bad config) or
    nets.BlobError (a network blob that is not the expected network), both naming the file.
    """
    policy_blob, vae_blob, config_text, counters_text = read_policy_sections(path)
    try:
        policy = nets.policy_from_blob(policy_blob)
    except nets.BlobError as e:
        raise nets.BlobError(f"{path}: policy: {e}") from None
    try:
        encoder = nets.encoder_from_blob(vae_blob)
    except nets.BlobError as e:
        raise nets.BlobError(f"{path}: VAE: {e}") from None
    try:
        config = yaml.safe_load(config_text)
    except yaml.YAMLError as e:
        raise PolicyFileError(f"{path}: section 'config' is not valid YAML: {e}") from None
    if not isinstance(config, dict):
        raise PolicyFileError(f"{path}: section 'config' is not a YAML mapping")
    try:
        counters = parse_counters(counters_text)
    except PolicyFileError as e:
        raise PolicyFileError(f"{path}: {e}") from None
    return PolicyFile(encoder, policy, config, counters)
