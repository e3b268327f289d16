#include "learner/learner_endpoints.h"

namespace navrl::learner {

using dds::TopicKind;

LearnerEndpoints::LearnerEndpoints(dds::Participant& p)
    : experience(p, TopicKind::kExperience),
      depth(p, TopicKind::kDepthFrame),
      episode_end(p, TopicKind::kEpisodeEnd),
      status(p, TopicKind::kActorStatus),
      weights(p, TopicKind::kWeights),
      control(p, TopicKind::kControl) {}

}  // namespace navrl::learner
