#pragma once
// The DDS endpoints of the learner (DESIGN.md §1, §8): it reads experience chunks, depth
// frames, episode ends and actor heartbeats; it writes weights and control.

#include "actor_statusPubSubTypes.h"
#include "controlPubSubTypes.h"
#include "dds/endpoint.h"
#include "depth_framePubSubTypes.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "weightsPubSubTypes.h"

namespace navrl::learner {

struct LearnerEndpoints {
  explicit LearnerEndpoints(dds::Participant& p);

  dds::Reader<msg::ExperienceChunkPubSubType> experience;
  dds::Reader<msg::DepthFramePubSubType> depth;
  dds::Reader<msg::EpisodeEndPubSubType> episode_end;
  dds::Reader<msg::ActorStatusPubSubType> status;
  dds::Writer<msg::WeightsPubSubType> weights;
  dds::Writer<msg::ControlPubSubType> control;
};

}  // namespace navrl::learner
