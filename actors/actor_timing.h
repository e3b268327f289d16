#pragma once
// What `navrl actor --timing-json FILE` writes when it exits, and `navrl bench e2e` reads:
// the wall time of the actor's loop from its first chunk on (start-up and the wait for the
// first weights are left out), split into the stages below so that they add up to loop_s.
// Flat JSON (util/json.h): actor_id, num_envs, env_steps, chunks, loop_s and <key>_s for
// each stage [s]. Header-only, so the learner's bench reads what the actor writes without
// linking the actor library.

#include <array>

namespace navrl::actors {

struct TimingStage {
  const char* key;
  const char* what;
};

inline constexpr std::array<TimingStage, 8> kTimingStages = {{
    {"render", "depth rendering (the rasteriser by default), the renders of resets included"},
    {"physics", "ODE step and the controller"},
    {"env_other", "rest of the env step: reward, episode end, resets and world generation"},
    {"encoder", "VAE encoder mu of the batch's images"},
    {"policy", "actor-critic forward"},
    {"dds",
     "writing chunks, episode ends, depth frames and heartbeats; taking control and "
     "weights (loading them included)"},
    {"wait", "paused, or waiting for weights or control (sync mode)"},
    {"other", "the rest of the loop: action sampling, chunk assembly, progress lines"},
}};

}  // namespace navrl::actors
