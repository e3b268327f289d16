"""Shared by the deploy/python tests: where the repository and the navrl binary are, and a
runner for navrl subcommands that shows their output when they fail."""

import os
import subprocess
import sys

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.append(os.path.join(REPO, "deploy", "python"))  # PYTHONPATH, if set, comes first

import torch  # noqa: E402

torch.set_num_threads(1)  # a 2-core machine shared with builds and other tests

REFERENCE_POLICY = os.path.join(REPO, "deploy", "models", "policy_128x72.ckpt")
REFERENCE_GRU_POLICY = os.path.join(REPO, "deploy", "models", "policy_128x72_gru.ckpt")


def navrl_binary():
    """$NAVRL_BINARY (CMake passes the target file), else build/bin/navrl."""
    path = os.environ.get("NAVRL_BINARY", os.path.join(REPO, "build", "bin", "navrl"))
    if not os.access(path, os.X_OK):
        raise RuntimeError(f"navrl binary '{path}' is missing (build it or set NAVRL_BINARY)")
    return path


def navrl(*args, timeout=120, check=True):
    """Runs `navrl ARGS` in the repository root (deploy/models is found from there)."""
    p = subprocess.run([navrl_binary(), *args], cwd=REPO, capture_output=True, text=True,
                       timeout=timeout)
    if check and p.returncode != 0:
        raise AssertionError(
            f"navrl {' '.join(args)} exited with {p.returncode}\n--- stdout\n{p.stdout[-4000:]}"
            f"\n--- stderr\n{p.stderr[-4000:]}"
        )
    return p
