#include "actors/actor_endpoints.h"

namespace navrl::actors {

using dds::TopicKind;

ActorEndpoints::ActorEndpoints(dds::Participant& p)
    : experience(p, TopicKind::kExperience),
      depth(p, TopicKind::kDepthFrame),
      episode_end(p, TopicKind::kEpisodeEnd),
      status(p, TopicKind::kActorStatus),
      weights(p, TopicKind::kWeights),
      control(p, TopicKind::kControl) {}

}  // namespace navrl::actors
