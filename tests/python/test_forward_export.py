"""The Python networks reproduce navrl's forward pass on the reference policy: `navrl export
--checkpoint CK -o DIR` writes DIR/samples.npz with navrl's own inputs and outputs (float32):
depth [N,1,H,W] (normalised, the encoder input), mu [N,64], state [N,13] (raw), latent [N,64]
(what the policy was fed, = mu), action_mean [N,3], value [N,1], log_std [3]."""

import os
import tempfile
import unittest

import numpy as np
import torch

import support
from navrl import load_policy_file

# navrl and python3-torch run the same Debian libtorch 1.13 (bit-identical in a throwaway
# check); 1e-5 leaves room for other GEMM/conv kernels. Absolute for mu, means and log_std
# (order 1); relative too for values, which reach the hundreds where float32's spacing is ~3e-5.
TOLERANCE = 1e-5
SHAPES = {"mu": (None, 64), "state": (None, 13), "latent": (None, 64), "action_mean": (None, 3),
          "value": (None, 1), "log_std": (3,)}


class ForwardPassMatchesNavrl(unittest.TestCase):
    def test_python_forward_reproduces_navrl_export(self):
        probe = support.navrl("export", "--help", check=False)
        if probe.returncode != 0:
            self.fail(
                "`navrl export` is missing from this navrl binary (issue #16: `navrl export "
                "--checkpoint CK -o DIR` writes DIR/samples.npz); without it the Python "
                f"forward pass cannot be compared with navrl's.\n{probe.stderr.strip()[-500:]}"
            )
        with tempfile.TemporaryDirectory() as out:
            support.navrl("export", "--checkpoint", support.REFERENCE_POLICY, "-o", out,
                          timeout=300)
            path = os.path.join(out, "samples.npz")
            self.assertTrue(os.path.exists(path),
                            f"navrl export wrote no {path}: {os.listdir(out)}")
            with np.load(path) as npz:
                s = {k: npz[k] for k in npz.files}
        pf = load_policy_file(support.REFERENCE_POLICY)
        missing = {"depth", *SHAPES} - set(s)
        self.assertFalse(missing, f"samples.npz lacks {sorted(missing)} (has {sorted(s)})")
        n = s["depth"].shape[0]
        self.assertGreater(n, 0)
        self.assertEqual(s["depth"].shape, (n, 1, pf.encoder.height, pf.encoder.width))
        for key, shape in SHAPES.items():
            want = tuple(n if d is None else d for d in shape)
            self.assertEqual(s[key].shape, want, key)
            self.assertEqual(s[key].dtype, np.float32, key)

        with torch.no_grad():
            mu = pf.encoder.mu(torch.from_numpy(s["depth"])).numpy()
            # The policy gets navrl's latent, so an encoder difference cannot hide in it.
            out = pf.policy.act(torch.from_numpy(s["state"]), torch.from_numpy(s["latent"]))
        np.testing.assert_array_equal(s["latent"], s["mu"], "navrl's latent is its mu")
        np.testing.assert_allclose(mu, s["mu"], rtol=0, atol=TOLERANCE, err_msg="encoder mu")
        np.testing.assert_allclose(out.mean.numpy(), s["action_mean"], rtol=0, atol=TOLERANCE,
                                   err_msg="action mean")
        np.testing.assert_allclose(out.value.numpy(), s["value"], rtol=TOLERANCE, atol=TOLERANCE,
                                   err_msg="value")
        np.testing.assert_allclose(out.log_std.numpy(), s["log_std"], rtol=0, atol=TOLERANCE,
                                   err_msg="log_std")
        # The comparison covers the raw state clip only if some sample goes beyond it.
        raw_clip = float(pf.policy.obs_raw_clip)
        self.assertGreater(np.abs(s["state"]).max(), raw_clip,
                           f"no sample's state exceeds obs_raw_clip {raw_clip}: the clip is "
                           "untested (export more or other samples)")
        print(f"[ measured ] {n} samples: max |mu diff| {np.abs(mu - s['mu']).max():.2e}, "
              f"max |mean diff| {np.abs(out.mean.numpy() - s['action_mean']).max():.2e}")

    def test_python_gru_policy_carries_the_state_like_navrl(self):
        # The GRU reference: samples.npz adds hidden (the state each sample's step started
        # from, carried along the flights) and hidden_out (navrl's state after the step).
        with tempfile.TemporaryDirectory() as out:
            support.navrl("export", "--checkpoint", support.REFERENCE_GRU_POLICY, "-o", out,
                          timeout=300)
            with np.load(os.path.join(out, "samples.npz")) as npz:
                s = {k: npz[k] for k in npz.files}
        pf = load_policy_file(support.REFERENCE_GRU_POLICY)
        units = pf.policy.rnn_units
        self.assertGreater(units, 0, "policy_128x72_gru.ckpt holds no GRU policy")
        n = s["state"].shape[0]
        for key in ("hidden", "hidden_out"):
            self.assertEqual(s[key].shape, (n, units), key)
        self.assertGreater(np.abs(s["hidden"]).max(), 0.05, "the samples' states are all zero")
        with torch.no_grad():
            out, h = pf.policy.act(torch.from_numpy(s["state"]), torch.from_numpy(s["latent"]),
                                   torch.from_numpy(s["hidden"]))
        np.testing.assert_allclose(out.mean.numpy(), s["action_mean"], rtol=0, atol=TOLERANCE,
                                   err_msg="action mean")
        np.testing.assert_allclose(h.numpy(), s["hidden_out"], rtol=0, atol=TOLERANCE,
                                   err_msg="hidden_out")
        with self.assertRaisesRegex(ValueError, "needs its hidden state"):
            pf.policy.act(torch.from_numpy(s["state"]), torch.from_numpy(s["latent"]))


if __name__ == "__main__":
    unittest.main()
