"""navrl's networks in PyTorch, loaded from navrl network blobs.

A blob (common/nets/net_blob.cpp) is a libtorch `torch::serialize::OutputArchive`: a
TorchScript zip whose root module has the string attribute `navrl_architecture` and, as
submodules, parameters and buffers, the parameters and buffers of the C++ module under
their registered names ("net.trunk.0.weight", "encoder.block1.bn1.running_mean", ...).
`torch.jit.load` reads it; the modules here have the same names, so the state loads with
`load_state_dict(strict=True)` and the forward passes are the C++ ones op for op:

  VaeEncoder (common/nets/vae.cpp, thesis appendix B.1): relu(conv1 5x5/2 p2) -> conv2 5x5/2
    p2 (no ReLU) -> three ResBlocks (BN-ReLU-conv3x3/2 p1-BN-ReLU-conv3x3 p1, plus a 1x1/2
    shortcut) -> ReLU -> flatten (C, H, W order) -> relu(fc1) -> fc2 = mu (64) || log var (64).
    BatchNorm in eval mode: the running statistics, eps 1e-5.
  PolicyNet (common/nets/policy.cpp, actor_critic.cpp, thesis §5.1.3): the 13 state features
    clipped to +-obs_raw_clip, normalised by obs_mean/obs_std and clipped to +-obs_clip; the
    64 latent features as they are; MLP 77-256-128-64 with ELU; linear mean head, the
    state-independent log_std, linear value head; value clipped to +-5 then denormalised by
    value_std/value_mean (what navrl's actors report, nets/policy_inference.cpp).
"""

import io
import re
from typing import NamedTuple

import torch
from torch import nn

STATE_DIM = 13  # sim/observation_layout.h: s_t, thesis eq. 4.2/4.3
LATENT_DIM = 64  # z_t: mu of the VAE encoder
OBS_DIM = STATE_DIM + LATENT_DIM  # 77
ACTION_DIM = 3
VALUE_CLIP = 5.0  # PolicyNetImpl::kValueClip, rl_games' value normaliser clip
POLICY_ARCHITECTURE = "policy/77-256-128-64-3/state-norm-13/v2"  # nets/policy_inference.h

_IMAGE_ARCHITECTURE = re.compile(r"^(vae|vae_encoder)/(\d+)x(\d+)/latent(\d+)$")


class BlobError(ValueError):
    """A blob is not a navrl network archive, or is for another architecture."""


def read_blob(blob):
    """(architecture, {name: tensor}) of a navrl network blob: parameters and buffers."""
    blob = bytes(blob)
    try:
        module = torch.jit.load(io.BytesIO(blob), map_location="cpu")
    except Exception as e:  # torch raises RuntimeError subclasses with long C++ traces
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise BlobError(
            f"network blob of {len(blob)} bytes is not a libtorch archive (truncated or "
            f"corrupt): {first}"
        ) from None
    if not module._c.hasattr("navrl_architecture"):
        raise BlobError("network blob has no navrl architecture record (not a navrl network)")
    architecture = module._c.getattr("navrl_architecture")
    if not isinstance(architecture, str):
        raise BlobError("network blob's navrl_architecture is not a string (not a navrl network)")
    state = {n: t.detach().clone() for n, t in module.named_parameters()}
    state.update({n: t.detach().clone() for n, t in module.named_buffers()})
    return architecture, state


def image_size_of(architecture):
    """(height, width) from "vae/<H>x<W>/latent64" or "vae_encoder/<H>x<W>/latent64"."""
    m = _IMAGE_ARCHITECTURE.match(architecture)
    if not m or int(m.group(4)) != LATENT_DIM:
        raise BlobError(
            f"architecture '{architecture}' is not a VAE or VAE encoder of navrl "
            f"(expected vae/<H>x<W>/latent{LATENT_DIM} or vae_encoder/<H>x<W>/latent{LATENT_DIM})"
        )
    return int(m.group(2)), int(m.group(3))


def _conv_out(size, kernel, stride, padding):
    return (size + 2 * padding - kernel) // stride + 1


def encoder_feature_sizes(height, width):
    """(h, w) after conv1, conv2, block1, block2, block3; as nets::encoder_feature_sizes."""
    sizes, h, w = [], height, width
    for _ in range(2):  # conv1, conv2: 5x5, stride 2, padding 2
        h, w = _conv_out(h, 5, 2, 2), _conv_out(w, 5, 2, 2)
        sizes.append((h, w))
    for _ in range(3):  # residual blocks: 3x3, stride 2, padding 1
        h, w = _conv_out(h, 3, 2, 1), _conv_out(w, 3, 2, 1)
        sizes.append((h, w))
    if h < 1 or w < 1:
        raise ValueError(f"VAE: image {height}x{width} too small for five stride-2 stages")
    return sizes


class ResBlock(nn.Module):
    """DroNet-style ResNet8 block: BN-ReLU-conv3x3/2-BN-ReLU-conv3x3 + 1x1/2 shortcut."""

    def __init__(self, cin, cout):
        super().__init__()
        self.bn1 = nn.BatchNorm2d(cin)
        self.conv1 = nn.Conv2d(cin, cout, 3, stride=2, padding=1)
        self.bn2 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1)
        self.shortcut = nn.Conv2d(cin, cout, 1, stride=2)

    def forward(self, x):
        y = self.conv1(torch.relu(self.bn1(x)))
        y = self.conv2(torch.relu(self.bn2(y)))
        return y + self.shortcut(x)


class VaeEncoder(nn.Module):
    """The depth VAE's encoder: [N, 1, H, W] normalised depth -> [N, 128] = mu || log var."""

    def __init__(self, height, width):
        super().__init__()
        self.height, self.width = height, width
        last_h, last_w = encoder_feature_sizes(height, width)[-1]
        self.flat_dim = 128 * last_h * last_w
        self.conv1 = nn.Conv2d(1, 32, 5, stride=2, padding=2)
        self.conv2 = nn.Conv2d(32, 32, 5, stride=2, padding=2)
        self.block1 = ResBlock(32, 32)
        self.block2 = ResBlock(32, 64)
        self.block3 = ResBlock(64, 128)
        self.fc1 = nn.Linear(self.flat_dim, 128)
        self.fc2 = nn.Linear(128, 2 * LATENT_DIM)

    @property
    def architecture(self):
        return f"vae_encoder/{self.height}x{self.width}/latent{LATENT_DIM}"

    def forward(self, x):
        _check_shape(x, (None, 1, self.height, self.width), "encoder input (normalised depth)")
        y = torch.relu(self.conv1(x))
        y = self.conv2(y)
        y = self.block3(self.block2(self.block1(y)))
        y = torch.relu(y).flatten(1)
        return self.fc2(torch.relu(self.fc1(y)))

    def mu(self, x):
        """[N, 64]: the latent navrl's policy consumes (the first half of fc2's output)."""
        return self.forward(x)[:, :LATENT_DIM]


class PolicyOutput(NamedTuple):
    mean: torch.Tensor  # [N, 3] Gaussian mean of the action (u, w, r) / max, before clipping
    log_std: torch.Tensor  # [3] state-independent log sigma
    value: torch.Tensor  # [N, 1] the critic's estimate, un-normalised (as in chunks)
    value_normalized: torch.Tensor  # [N, 1] the value head's raw output


def gru_policy_architecture(rnn_units):
    """nets::policy_architecture(H): the POLICY blob architecture of a GRU policy."""
    return f"policy/gru{rnn_units}-77+{rnn_units}-256-128-64-3/state-norm-13/v2"


def policy_rnn_units(architecture):
    """0 for the MLP policy, H for a GRU policy's architecture, None for anything else."""
    if architecture == POLICY_ARCHITECTURE:
        return 0
    m = re.fullmatch(r"policy/gru(\d+)-.*", architecture)
    if m and int(m.group(1)) > 0 and architecture == gru_policy_architecture(int(m.group(1))):
        return int(m.group(1))
    return None


class ActorCritic(nn.Module):
    """Shared MLP 77-256-128-64 (ELU), linear mean and value heads, log_std parameter. With
    rnn_units H > 0 (nets/actor_critic.h): a GRU cell on the normalised observation whose
    state enters the trunk beside it, (77 + H)-256-128-64."""

    def __init__(self, rnn_units=0):
        super().__init__()
        self.rnn_units = rnn_units
        if rnn_units:
            self.gru = nn.GRUCell(OBS_DIM, rnn_units)
        self.trunk = nn.Sequential(
            nn.Linear(OBS_DIM + rnn_units, 256), nn.ELU(), nn.Linear(256, 128), nn.ELU(),
            nn.Linear(128, 64), nn.ELU(),
        )
        self.mu_head = nn.Linear(64, ACTION_DIM)
        self.value_head = nn.Linear(64, 1)
        self.log_std = nn.Parameter(torch.zeros(ACTION_DIM))

    def forward(self, obs, hidden=None):
        """(mean, log_std, value) for the MLP; a GRU policy also returns its new state."""
        if not self.rnn_units:
            features = self.trunk(obs)
            return self.mu_head(features), self.log_std, self.value_head(features)
        h = self.gru(obs, hidden)
        features = self.trunk(torch.cat([obs, h], 1))
        return self.mu_head(features), self.log_std, self.value_head(features), h


class PolicyNet(nn.Module):
    """The POLICY blob's network: raw observations [N, 77] in, PolicyOutput out. A GRU policy
    (rnn_units > 0) takes and returns its state: forward(obs, hidden) -> (PolicyOutput, h)."""

    def __init__(self, rnn_units=0):
        super().__init__()
        self.rnn_units = rnn_units
        self.architecture = gru_policy_architecture(rnn_units) if rnn_units else POLICY_ARCHITECTURE
        self.net = ActorCritic(rnn_units)
        self.register_buffer("obs_raw_clip", torch.full((1,), 5.0))
        self.register_buffer("obs_mean", torch.zeros(STATE_DIM))
        self.register_buffer("obs_std", torch.ones(STATE_DIM))
        self.register_buffer("obs_clip", torch.full((1,), 5.0))
        self.register_buffer("value_mean", torch.zeros(1))
        self.register_buffer("value_std", torch.ones(1))

    def normalize(self, obs):
        """The actor-critic's input: clipped, normalised state || latent as it is."""
        _check_shape(obs, (None, OBS_DIM), "policy observation [state (13) | latent (64)]")
        raw, clip = float(self.obs_raw_clip.item()), float(self.obs_clip.item())
        state = obs[:, :STATE_DIM].clamp(-raw, raw)
        latent = obs[:, STATE_DIM:]
        return torch.cat([((state - self.obs_mean) / self.obs_std).clamp(-clip, clip), latent], 1)

    def denormalize_value(self, v):
        return v.clamp(-VALUE_CLIP, VALUE_CLIP) * self.value_std + self.value_mean

    def forward(self, obs, hidden=None):
        if not self.rnn_units:
            mean, log_std, value = self.net(self.normalize(obs))
            return PolicyOutput(mean, log_std, self.denormalize_value(value), value)
        if hidden is None:
            raise ValueError(f"a GRU policy ({self.rnn_units} units) needs its hidden state "
                             f"[N, {self.rnn_units}] (zeros at an episode's start)")
        _check_shape(hidden, (obs.shape[0], self.rnn_units), "GRU hidden state")
        mean, log_std, value, h = self.net(self.normalize(obs), hidden)
        return PolicyOutput(mean, log_std, self.denormalize_value(value), value), h

    def act(self, state, latent, hidden=None):
        """forward() of [state | latent]: state [N, 13] raw, latent [N, 64] (encoder mu)."""
        return self.forward(torch.cat([state, latent], 1), hidden)


def _check_shape(x, shape, what):
    if not isinstance(x, torch.Tensor):
        raise TypeError(f"{what}: expected a torch.Tensor, got {type(x).__name__}")
    ok = x.dim() == len(shape) and all(s is None or s == d for s, d in zip(shape, x.shape))
    if not ok:
        want = "[" + ", ".join("N" if s is None else str(s) for s in shape) + "]"
        raise ValueError(f"{what}: expected shape {want}, got {list(x.shape)}")


def _load_state(module, state, architecture):
    try:
        module.load_state_dict(state, strict=True)
    except RuntimeError as e:
        raise BlobError(
            f"network blob for '{architecture}' does not match the network's parameters: "
            f"{str(e).strip()}"
        ) from None
    module.eval()  # BatchNorm on running statistics, as navrl's inference
    module.requires_grad_(False)
    return module


def policy_from_blob(blob):
    """PolicyNet (eval mode) from a POLICY blob; BlobError for anything else."""
    architecture, state = read_blob(blob)
    units = policy_rnn_units(architecture)
    if units is None:
        raise BlobError(
            f"network blob is for architecture '{architecture}', expected '{POLICY_ARCHITECTURE}'"
            f" or a GRU policy's ('{gru_policy_architecture(64)}')"
        )
    return _load_state(PolicyNet(units), state, architecture)


def encoder_from_blob(blob):
    """VaeEncoder (eval mode) from an ENCODER blob ("vae_encoder/<H>x<W>/latent64") or a
    VAE model blob ("vae/<H>x<W>/latent64", encoder + decoder: the encoder part is taken,
    as nets::encoder_blob_of does)."""
    architecture, state = read_blob(blob)
    height, width = image_size_of(architecture)
    if architecture.startswith("vae/"):
        state = {n[len("encoder.") :]: t for n, t in state.items() if n.startswith("encoder.")}
    return _load_state(VaeEncoder(height, width), state, architecture)
