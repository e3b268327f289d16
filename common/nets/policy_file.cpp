#include "nets/policy_file.h"

#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "nets/vae_inference.h"
#include "util/sections.h"

namespace navrl::nets {

std::vector<std::uint8_t> encode_policy_file(const PolicyFile& p) {
  std::ostringstream counters;
  counters << std::hexfloat;
  for (const auto& [k, v] : p.counters) counters << k << ' ' << v << '\n';
  // The trainer state has a "policy" section of its own, the trained weights; the file's is
  // p.policy (the weights' average with ppo.ema_decay), so that is what eval flies and what
  // --init-from trains on from. A policy-only file gets just that section.
  Sections ppo;
  if (!p.trainer.empty()) ppo = unpack_sections(p.trainer, "policy file: trainer state");
  ppo["policy"] = p.policy;
  return pack_sections({{"ppo", pack_sections(ppo)},
                        {"policy_vae", p.vae_model},
                        {"config", to_bytes(p.config_yaml)},
                        {"counters", to_bytes(counters.str())}});
}

PolicyFile read_policy_file(const std::string& path) {
  const Sections s = unpack_sections(read_file(path), path);
  PolicyFile p;
  const Sections ppo = unpack_sections(section(s, "ppo", path), path + " (ppo)");
  p.policy = section(ppo, "policy", path + " (ppo)");
  if (ppo.count("adam")) p.trainer = section(s, "ppo", path);
  const auto trained = s.find("policy_vae");
  p.vae_model = trained != s.end() ? trained->second : vae_model_blob(section(s, "vae", path));
  p.config_yaml = to_text(section(s, "config", path));
  if (const auto c = s.find("counters"); c != s.end()) {
    std::istringstream is(to_text(c->second));
    std::string k, v;
    while (is >> k >> v) p.counters[k] = std::strtod(v.c_str(), nullptr);
  }
  return p;
}

}  // namespace navrl::nets
