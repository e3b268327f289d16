#!/usr/bin/env python3
"""navrl export as a user runs it: the committed reference policy exported, the ONNX files
checked by the ONNX project's own checker and shape inference (Debian python3-onnx), model.yaml
and samples.npz read back, and the deployment example (deploy/example/fly_onnx.py, OpenCV dnn)
reproducing navrl's commands from the samples.

usage: check_onnx_export.py NAVRL_BINARY SOURCE_DIR
"""

import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import onnx
import yaml

NAVRL, SOURCE = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(SOURCE, "deploy", "example"))
import fly_onnx  # noqa: E402

CHECKPOINT = os.path.join(SOURCE, "deploy", "models", "policy_128x72.ckpt")


def dims(value_info):
    return [d.dim_param or d.dim_value for d in value_info.type.tensor_type.shape.dim]


class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = cls.tmp.name
        run = subprocess.run([NAVRL, "export", "--checkpoint", CHECKPOINT, "-o", cls.dir,
                              "--samples", "32"], capture_output=True, text=True, timeout=300)
        if run.returncode != 0:
            raise AssertionError(f"navrl export failed ({run.returncode}):\n{run.stderr}")
        cls.stdout = run.stdout
        with open(os.path.join(cls.dir, "model.yaml")) as f:
            cls.model = yaml.safe_load(f)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def load(self, name):
        m = onnx.load(os.path.join(self.dir, name))
        onnx.checker.check_model(m, full_check=True)
        return onnx.shape_inference.infer_shapes(m, strict_mode=True)

    def test_encoder_onnx_is_valid_with_the_camera_shape(self):
        m = self.load("encoder.onnx")
        cam = self.model["camera"]
        self.assertEqual([i.name for i in m.graph.input], ["depth"])
        self.assertEqual(dims(m.graph.input[0]), ["N", 1, cam["height_px"], cam["width_px"]])
        self.assertEqual([(o.name, dims(o)) for o in m.graph.output], [("mu", ["N", 64])])
        self.assertEqual([o.version for o in m.opset_import], [10])

    def test_policy_onnx_is_valid_with_state_latent_in_and_action_value_out(self):
        m = self.load("policy.onnx")
        self.assertEqual([(i.name, dims(i)) for i in m.graph.input],
                         [("state", ["N", 13]), ("latent", ["N", 64])])
        self.assertEqual([(o.name, dims(o)) for o in m.graph.output],
                         [("action_mean", ["N", 3]), ("value", ["N", 1])])
        # every initializer is used by a node (nothing stale left in the file)
        used = {i for n in m.graph.node for i in n.input}
        self.assertEqual([t.name for t in m.graph.initializer if t.name not in used], [])

    def test_model_yaml_and_samples_agree_and_verification_passed(self):
        v = self.model["verification"]
        self.assertEqual(v["samples"], 32)
        for key in ("mu_max_abs_diff", "action_mean_max_abs_diff", "value_max_rel_diff"):
            self.assertLess(v[key], 1e-4, key)
        s = np.load(os.path.join(self.dir, "samples.npz"))
        cam = self.model["camera"]
        self.assertEqual(s["depth"].shape, (32, 1, cam["height_px"], cam["width_px"]))
        self.assertEqual(s["state"].shape, (32, 13))
        self.assertEqual(s["mu"].shape, (32, 64))
        self.assertEqual(s["action_mean"].shape, (32, 3))
        self.assertEqual(s["value"].shape, (32, 1))
        self.assertTrue(np.array_equal(s["mu"], s["latent"]))
        self.assertTrue(((s["depth"] >= 0) & (s["depth"] <= 1)).all())
        self.assertEqual(len(self.model["action"]), 3)
        self.assertEqual(self.model["control_period_s"], 0.2)

    def test_deployment_example_reproduces_navrls_commands(self):
        self.assertEqual(fly_onnx.main([self.dir, "--check", "--tolerance", "1e-4"]), 0)

    def test_symmetric_policy_commands_the_mirror_image_on_the_mirrored_step(self):
        # model.yaml's symmetric flag on the same ONNX files: the example then runs the mirror
        # stream, and the mirror image of a step (depth flipped, state by mirror.state_sign)
        # gets the mirrored command; the network alone does not.
        self.assertIn(self.model["symmetric"], (True, False))
        sym_dir = os.path.join(self.dir, "symmetric")
        os.makedirs(sym_dir, exist_ok=True)
        for name in ("encoder.onnx", "policy.onnx", "samples.npz"):
            if not os.path.exists(os.path.join(sym_dir, name)):
                os.symlink(os.path.join(self.dir, name), os.path.join(sym_dir, name))
        model = dict(self.model, symmetric=True)
        with open(os.path.join(sym_dir, "model.yaml"), "w") as f:
            yaml.safe_dump(model, f)
        sym, plain = fly_onnx.Policy(sym_dir), fly_onnx.Policy(self.dir)
        self.assertTrue(sym.symmetric)
        s = np.load(os.path.join(self.dir, "samples.npz"))
        sign = np.array(self.model["mirror"]["state_sign"], np.float32)
        action_sign = np.array(self.model["mirror"]["action_sign"], np.float32)
        np.testing.assert_array_equal(action_sign, [1, 1, -1])
        max_range = self.model["camera"]["max_range_m"]
        plain_gap = 0.0
        for i in range(8):
            depth_m = np.where(s["depth"][i, 0] >= 1.0, np.nan, s["depth"][i, 0] * max_range)
            depth_m = np.maximum(depth_m, 1e-3).astype(np.float32)
            state, state_m = s["state"][i], s["state"][i] * sign
            a, a_m = sym.command(depth_m, state), sym.command(depth_m[:, ::-1], state_m)
            np.testing.assert_allclose(a_m, action_sign * a, atol=1e-5)
            b, b_m = plain.command(depth_m, state), plain.command(depth_m[:, ::-1], state_m)
            plain_gap = max(plain_gap, float(np.max(np.abs(b_m - action_sign * b))))
        self.assertGreater(plain_gap, 1e-3)
        # --check on a symmetric export replays the recorded network (one stream).
        self.assertEqual(fly_onnx.main([sym_dir, "--check", "--tolerance", "1e-4"]), 0)

    def test_deployment_example_reproduces_the_symmetric_gru_files_network(self):
        # The committed GRU file (policy.symmetric): --check replays the recorded network, each
        # sample from its recorded recurrent state, within the export's tolerance.
        with tempfile.TemporaryDirectory() as out:
            gru = os.path.join(SOURCE, "deploy", "models", "policy_128x72_gru.ckpt")
            run = subprocess.run([NAVRL, "export", "--checkpoint", gru, "-o", out, "--samples",
                                  "16"], capture_output=True, text=True, timeout=300)
            self.assertEqual(run.returncode, 0, run.stderr)
            with open(os.path.join(out, "model.yaml")) as f:
                self.assertTrue(yaml.safe_load(f)["symmetric"])
            self.assertEqual(fly_onnx.main([out, "--check", "--tolerance", "1e-4"]), 0)

    def test_deployment_example_refuses_a_depth_image_of_the_wrong_size(self):
        p = fly_onnx.Policy(self.dir)
        with self.assertRaisesRegex(ValueError, "expected"):
            p.preprocess(np.ones((10, 10), np.float32))

    def test_build_state_by_hand(self):
        # yawed +90 deg about z: world +x is body -y. Goal 2 m ahead in world x, 1 m up:
        # p_WB - p_WG = (-2, 0, -1) -> in B (R_BW = Rz(-90)): (0, 2, -1); v_W = (1, 0, 0) ->
        # v_B = (0, -1, 0).
        c = np.cos(np.pi / 4)
        s = fly_onnx.build_state([0, 0, 1], [1, 0, 0], [-c, 0, 0, -c], [0, 0, 0.5], [2, 0, 2])
        np.testing.assert_allclose(s[0:3], [0, 2, -1], atol=1e-6)
        np.testing.assert_allclose(s[3:6], [0, -1, 0], atol=1e-6)
        np.testing.assert_allclose(s[6:10], [c, 0, 0, c], atol=1e-6)  # sign flipped to w >= 0
        np.testing.assert_allclose(s[10:13], [0, 0, 0.5])

    def test_missing_checkpoint_is_refused_with_its_path(self):
        run = subprocess.run([NAVRL, "export", "--checkpoint", "/nonexistent/p.ckpt", "-o",
                              os.path.join(self.dir, "x")], capture_output=True, text=True,
                             timeout=60)
        self.assertNotEqual(run.returncode, 0)
        self.assertIn("/nonexistent/p.ckpt", run.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
