"""navrl.load_policy_file on the committed reference policy, and clear errors for every way a
policy file can be cut, corrupted or incomplete."""

import os
import struct
import tempfile
import unittest

import torch

import support
from navrl import BlobError, PolicyFileError, SectionsError, load_policy_file, nets
from navrl.sections import pack_sections, unpack_sections

with open(support.REFERENCE_POLICY, "rb") as f:
    REFERENCE = f.read()


class ReferencePolicy(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.pf = load_policy_file(support.REFERENCE_POLICY)

    def test_has_the_fast_preset_networks_config_and_counters(self):
        self.assertEqual(self.pf.encoder.architecture, "vae_encoder/72x128/latent64")
        self.assertEqual(self.pf.policy.architecture, nets.POLICY_ARCHITECTURE)
        self.assertEqual(self.pf.config["run"]["preset"], "fast")
        # deploy/models/README.md: the reference policy is the checkpoint of iteration 5000.
        self.assertEqual(self.pf.counters["iteration"], 5000.0)
        self.assertFalse(self.pf.encoder.training)  # BatchNorm on running statistics
        self.assertFalse(self.pf.policy.training)

    def test_forward_shapes(self):
        with torch.no_grad():
            mu = self.pf.encoder.mu(torch.full((2, 1, 72, 128), 0.5))
            out = self.pf.policy.act(torch.zeros(2, 13), mu)
        self.assertEqual(mu.shape, (2, 64))
        self.assertEqual((out.mean.shape, out.log_std.shape, out.value.shape),
                         ((2, 3), (3,), (2, 1)))

    def test_clips_and_normalisers_on_hand_made_weights(self):
        # The samples of `navrl export` stay inside the value clip, so it is checked here on
        # a policy whose heads are constants: the trunk is irrelevant with zero head weights.
        p = nets.PolicyNet()
        with torch.no_grad():
            p.net.mu_head.weight.zero_()
            p.net.value_head.weight.zero_()
            p.value_std.fill_(2.0)
            p.value_mean.fill_(1.0)
            p.obs_mean.fill_(-1.0)
            p.obs_std.fill_(0.5)
            p.net.value_head.bias.fill_(10.0)  # normalised value 10 -> clipped to 5
            self.assertEqual(p(torch.zeros(1, 77)).value.item(), 5 * 2.0 + 1.0)
            p.net.value_head.bias.fill_(-7.0)  # -7 -> -5
            self.assertEqual(p(torch.zeros(1, 77)).value.item(), -5 * 2.0 + 1.0)
            p.net.value_head.bias.fill_(0.25)  # inside the clip: 0.25 * 2 + 1
            self.assertEqual(p(torch.zeros(1, 77)).value.item(), 1.5)
            obs = torch.zeros(1, 77)
            obs[0, 0], obs[0, 1], obs[0, 2] = 100.0, -2.0, -1.25  # state
            obs[0, 13] = 100.0  # latent: passes unnormalised and unclipped
            x = p.normalize(obs)[0]
        # 100 -> raw clip 5 -> (5 + 1) / 0.5 = 12 -> clip 5; -2 -> (-2 + 1) / 0.5 = -2;
        # -1.25 -> -0.5; a zero state feature -> (0 + 1) / 0.5 = 2.
        self.assertEqual(x[:4].tolist(), [5.0, -2.0, -0.5, 2.0])
        self.assertEqual(x[13].item(), 100.0)

    def test_wrong_input_shapes_are_refused_with_the_expected_shape(self):
        with self.assertRaisesRegex(ValueError,
                                    r"expected shape \[N, 1, 72, 128\], got \[1, 1, 128, 72\]"):
            self.pf.encoder(torch.zeros(1, 1, 128, 72))
        with self.assertRaisesRegex(ValueError, r"expected shape \[N, 77\], got \[4, 76\]"):
            self.pf.policy(torch.zeros(4, 76))

    def test_packing_the_sections_again_gives_the_same_bytes(self):
        self.assertEqual(pack_sections(unpack_sections(REFERENCE, "ref")), REFERENCE)


class BrokenPolicyFiles(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.sections = unpack_sections(REFERENCE, "ref")

    def tearDown(self):
        self.dir.cleanup()

    def write(self, data):
        path = os.path.join(self.dir.name, "policy.ckpt")
        with open(path, "wb") as f:
            f.write(data)
        return path

    def assert_refused(self, data, error, pattern):
        path = self.write(data)
        with self.assertRaisesRegex(error, pattern):
            load_policy_file(path)

    def test_truncated_files_name_the_part_that_is_cut(self):
        # Sections in name order: config, counters, policy_vae, ppo (std::map order).
        self.assert_refused(REFERENCE[:10], PolicyFileError,
                            r"policy\.ckpt: truncated at the header")
        self.assert_refused(REFERENCE[:20], PolicyFileError, "truncated at a section name")
        self.assert_refused(REFERENCE[:30], PolicyFileError, "truncated at section 'config'")
        self.assert_refused(REFERENCE[:-100], PolicyFileError, "truncated at section 'ppo' "
                            rf"\({len(REFERENCE) - 100} bytes\)")
        self.assert_refused(b"", PolicyFileError, r"truncated at the header \(0 bytes\)")

    def test_every_cut_of_the_file_is_refused(self):
        # A cut anywhere in the 6 MB is refused by the container (sizes and CRCs), never
        # handed to torch; every 4099th byte, an odd stride, so every field is hit.
        for n in range(0, len(REFERENCE), 4099):
            with self.assertRaises(SectionsError, msg=f"cut at {n}"):
                unpack_sections(REFERENCE[:n], "cut")

    def test_a_flipped_byte_names_the_corrupt_section(self):
        data = bytearray(REFERENCE)
        data[len(data) // 2] ^= 0x40  # inside policy_vae, the largest section
        self.assert_refused(bytes(data), PolicyFileError,
                            "section 'policy_vae' is corrupt \\(CRC mismatch\\)")

    def test_other_files_and_versions(self):
        self.assert_refused(b"PK\x03\x04" + REFERENCE[4:], PolicyFileError,
                            r"not a navrl sections file \(bad magic\)")
        self.assert_refused(REFERENCE[:8] + struct.pack("<I", 2) + REFERENCE[12:], PolicyFileError,
                            "format version 2, expected 1")
        with self.assertRaisesRegex(PolicyFileError, r"cannot read '.*/missing\.ckpt'"):
            load_policy_file(os.path.join(self.dir.name, "missing.ckpt"))

    def test_missing_sections_are_named(self):
        del self.sections["config"]
        self.assert_refused(pack_sections(self.sections), PolicyFileError,
                            r"has no section 'config' \(sections: counters, policy_vae, ppo\)")
        ppo = unpack_sections(self.sections["ppo"], "ppo")
        del ppo["policy"]
        self.sections["ppo"] = pack_sections(ppo)
        self.assert_refused(pack_sections(self.sections), PolicyFileError,
                            r"policy\.ckpt \(ppo\): has no section 'policy'")

    def test_broken_blobs_with_good_crcs_are_refused_by_the_network_loader(self):
        ppo = unpack_sections(self.sections["ppo"], "ppo")
        ppo["policy"] = ppo["policy"][:5000]
        self.sections["ppo"] = pack_sections(ppo)
        self.assert_refused(pack_sections(self.sections), BlobError,
                            r"policy: network blob of 5000 bytes is not a libtorch archive")
        ppo["policy"] = self.sections["policy_vae"]  # a network of another architecture
        self.sections["ppo"] = pack_sections(ppo)
        self.assert_refused(pack_sections(self.sections), BlobError,
                            "is for architecture 'vae/72x128/latent64', expected "
                            "'policy/77-256-128-64-3/state-norm-13/v2'")
        with self.assertRaisesRegex(BlobError, "no navrl architecture record"):
            nets.read_blob(ppo["adam"])  # a libtorch archive, but an optimiser's

    def test_a_checkpoint_with_only_the_vae_trainer_section_loads(self):
        # Checkpoints before policy_vae: "vae" = [u64 steps][u64 size][model blob][adam].
        vae = self.sections.pop("policy_vae")
        self.sections["vae"] = struct.pack("<QQ", 12, len(vae)) + vae + b"adam state"
        path = self.write(pack_sections(self.sections))
        self.assertEqual(load_policy_file(path).encoder.architecture, "vae_encoder/72x128/latent64")
        self.sections["vae"] = struct.pack("<QQ", 12, len(vae) + 100) + vae
        self.assert_refused(pack_sections(self.sections), PolicyFileError,
                            r"VAE checkpoint is truncated \(model part\)")

    def test_bad_config_and_counters(self):
        self.sections["config"] = b"- just\n- a list\n"
        self.assert_refused(pack_sections(self.sections), PolicyFileError,
                            "'config' is not a YAML mapping")
        self.sections["config"] = b"run: {preset: fast}\n"
        self.sections["counters"] = b"iteration 0x1.1p+11\nlevel five\n"
        self.assert_refused(pack_sections(self.sections), PolicyFileError,
                            "counters: 'level' has value 'five', expected a number")


if __name__ == "__main__":
    unittest.main()
