#!/usr/bin/env python3
"""Runs a policy exported by `navrl export` on a stream of depth images and states and prints
the velocity commands it gives: the starting point for flying it on a real drone.

Only OpenCV's dnn module (Debian python3-opencv), NumPy and PyYAML are needed; no navrl code,
no libtorch. Everything the loop must reproduce comes from the export's model.yaml:

    depth [m] --preprocess--> encoder.onnx --mu--+
    state (estimator, goal) --build_state--------+--> policy.onnx --> clip, scale --> command

On a drone, replace `recorded_stream` with the camera driver and the state estimator, call
`Policy.command` once per control period (model.yaml control_period_s, 0.2 s) and send the
command to the flight controller's velocity interface (body-x forward and body-z vertical
velocity, yaw rate). What this example does not do, and a real system must: check the
estimator's health, time-align depth with state, and stop (hover) when either is stale.

Usage:
  fly_onnx.py EXPORT_DIR                 # replays EXPORT_DIR/samples.npz
  fly_onnx.py EXPORT_DIR --input F.npz   # arrays depth_m [N,H,W] (metres, NaN = no return)
                                         # and state [N,13], or samples.npz's layout
Exit status 0; with --check, 1 if the commands differ from the recorded navrl outputs by more
than --tolerance.
"""

import argparse
import os
import sys

import cv2
import numpy as np
import yaml


def quat_to_rotation(q_wxyz):
    """Rotation matrix R_WB of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q_wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def build_state(p_WB, v_WB_W, q_WB_wxyz, w_WB_B, p_WG, position_scale=1.0):
    """The 13-float state of model.yaml observation.state (navrl sim/task.h
    build_state_observation): position and velocity relative to the goal in the body frame,
    orientation with w >= 0, body rates. position_scale: 1, or X / 16 for a flight area X
    metres long when the export says the policy was trained with size normalisation."""
    q = np.asarray(q_WB_wxyz, dtype=np.float64)
    q = q / np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    R_BW = quat_to_rotation(q).T
    p_GB_B = R_BW @ (np.asarray(p_WB, float) - np.asarray(p_WG, float)) / position_scale
    v_GB_B = R_BW @ np.asarray(v_WB_W, float)
    return np.concatenate([p_GB_B, v_GB_B, q, np.asarray(w_WB_B, float)]).astype(np.float32)


class Policy:
    def __init__(self, export_dir):
        with open(os.path.join(export_dir, "model.yaml")) as f:
            self.model = yaml.safe_load(f)
        if self.model.get("format") != "navrl-export/1":
            raise ValueError(f"{export_dir}/model.yaml: format {self.model.get('format')!r}, "
                             "expected 'navrl-export/1' (written by navrl export)")
        cam = self.model["camera"]
        self.height, self.width = cam["height_px"], cam["width_px"]
        self.min_range_m, self.max_range_m = cam["min_range_m"], cam["max_range_m"]
        self.limits = np.array([a["max"] for a in self.model["action"]], dtype=np.float32)
        self.encoder = cv2.dnn.readNetFromONNX(os.path.join(export_dir, "encoder.onnx"))
        self.policy = cv2.dnn.readNetFromONNX(os.path.join(export_dir, "policy.onnx"))
        # A GRU policy's state (model.yaml recurrent_state): carried from step to step.
        self.rnn_units = int(self.model.get("recurrent_state", {}).get("units", 0))
        # A symmetric policy (model.yaml symmetric, policy.symmetric) also runs on the mirror
        # image of each step and commands the mean of both, the second mirrored back.
        self.symmetric = bool(self.model.get("symmetric", False))
        if self.symmetric:
            mirror = self.model["mirror"]
            self.state_sign = np.array(mirror["state_sign"], np.float32)
            self.action_sign = np.array(mirror["action_sign"], np.float32)
        self.reset()

    def reset(self):
        """Call when a flight (episode) starts: a GRU policy forgets what it saw."""
        # One recurrent state per stream: [0] the policy, [1] a symmetric policy's mirror stream.
        self.hidden = [np.zeros((1, self.rnn_units), np.float32) if self.rnn_units else None
                       for _ in range(2)]

    def preprocess(self, depth_m):
        """z-depth [m] (H x W, NaN/0/inf = no return) -> the encoder's [1,1,H,W] input."""
        d = np.asarray(depth_m, dtype=np.float32)
        if d.shape != (self.height, self.width):
            raise ValueError(f"depth image of shape {d.shape}, expected "
                             f"({self.height}, {self.width}): resize or crop to the camera "
                             "model of model.yaml first")
        no_return = ~np.isfinite(d) | (d <= 0) | (d > self.max_range_m)
        x = np.clip(d / self.max_range_m, 0.0, 1.0)
        x[d < self.min_range_m] = 0.0
        x[no_return] = 1.0
        return x.reshape(1, 1, self.height, self.width)

    def latent(self, depth_input):
        self.encoder.setInput(depth_input, "depth")
        return self.encoder.forward("mu")

    def act(self, state, mu, stream=0):
        """action_mean [3] in policy units and the critic's value; stream 1: the symmetric
        policy's mirror stream (its own recurrent state)."""
        self.policy.setInput(np.asarray(state, np.float32).reshape(1, -1), "state")
        self.policy.setInput(mu, "latent")
        if self.hidden[stream] is None:
            mean, value = self.policy.forward(["action_mean", "value"])
        else:
            self.policy.setInput(self.hidden[stream], "hidden")
            mean, value, hidden = self.policy.forward(["action_mean", "value", "hidden_out"])
            self.hidden[stream] = hidden.reshape(1, -1).copy()
        return mean.reshape(-1), float(value.reshape(-1)[0])

    def command(self, depth_m, state):
        """Velocity command (u [m/s], w [m/s], r [rad/s]) for one control step."""
        x = self.preprocess(depth_m)
        mean, _ = self.act(state, self.latent(x))
        if self.symmetric:
            flipped = np.ascontiguousarray(x[..., ::-1])
            mirrored, _ = self.act(np.asarray(state, np.float32) * self.state_sign,
                                   self.latent(flipped), stream=1)
            mean = 0.5 * (mean + self.action_sign * mirrored)
        return np.clip(mean, -1.0, 1.0) * self.limits


def recorded_stream(path, min_range_m, max_range_m):
    """(depth_m, state, navrl's action_mean or None, the recurrent state the step started
    from or None) per step of an .npz file."""
    data = np.load(path)
    if "depth_m" in data:
        depth_m = data["depth_m"]
    elif "depth" in data:
        # samples.npz holds the encoder input: back to metres as a sensor reports them,
        # 1.0 (no return) -> NaN, 0.0 (nearer than the min range) -> half the min range
        depth = data["depth"][:, 0]
        depth_m = np.where(depth >= 1.0, np.nan, depth * max_range_m)
        depth_m = np.where(depth <= 0.0, 0.5 * min_range_m, depth_m).astype(np.float32)
    else:
        raise ValueError(f"{path}: no 'depth_m' or 'depth' array")
    if "state" not in data:
        raise ValueError(f"{path}: no 'state' array")
    ref = data["action_mean"] if "action_mean" in data else None
    hidden = data["hidden"] if "hidden" in data else None
    for i in range(depth_m.shape[0]):
        yield (depth_m[i], data["state"][i], None if ref is None else ref[i],
               None if hidden is None else hidden[i])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("export_dir")
    ap.add_argument("--input", help="npz stream (default: EXPORT_DIR/samples.npz)")
    ap.add_argument("--check", action="store_true",
                    help="fail if commands differ from the recorded navrl outputs")
    ap.add_argument("--tolerance", type=float, default=1e-4)
    args = ap.parse_args(argv)

    policy = Policy(args.export_dir)
    if args.check and policy.symmetric:
        # samples.npz records the network itself (one stream), so that is what --check flies;
        # the symmetrised command is the mean of two such streams (Policy.command).
        print("symmetric policy: --check flies the network alone, as samples.npz recorded it",
              file=sys.stderr)
        policy.symmetric = False
    worst = 0.0
    steps = 0
    for depth_m, state, ref, hidden in recorded_stream(
            args.input or os.path.join(args.export_dir, "samples.npz"), policy.min_range_m,
            policy.max_range_m):
        if args.check and hidden is not None and policy.hidden[0] is not None:
            # The samples come from several flights: each step starts from its recorded state.
            policy.hidden[0] = np.asarray(hidden, np.float32).reshape(1, -1)
        cmd = policy.command(depth_m, state)
        print(f"step {steps:4d}  u={cmd[0]:+.3f} m/s  w={cmd[1]:+.3f} m/s  "
              f"r={cmd[2]:+.3f} rad/s")
        if ref is not None:
            worst = max(worst, float(np.max(np.abs(cmd - np.clip(ref, -1, 1) * policy.limits))))
        steps += 1
    print(f"{steps} steps; max |command - navrl's| = {worst:.2e}")
    if args.check and worst > args.tolerance:
        print(f"commands differ from navrl's by {worst:.2e} > {args.tolerance}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
