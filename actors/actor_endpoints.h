#pragma once
// The DDS endpoints of one actor process (DESIGN.md §1, §8): it writes experience chunks,
// sampled depth frames, episode ends and its heartbeat; it reads weights and control.
// Members are declared after the participant they borrow, so they are destroyed first.

#include "actor_statusPubSubTypes.h"
#include "controlPubSubTypes.h"
#include "dds/endpoint.h"
#include "depth_framePubSubTypes.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "weightsPubSubTypes.h"

namespace navrl::actors {

struct ActorEndpoints {
  explicit ActorEndpoints(dds::Participant& p);

  dds::Writer<msg::ExperienceChunkV2PubSubType> experience;
  dds::Writer<msg::DepthFramePubSubType> depth;
  dds::Writer<msg::EpisodeEndPubSubType> episode_end;
  dds::Writer<msg::ActorStatusPubSubType> status;
  dds::Reader<msg::WeightsPubSubType> weights;
  dds::Reader<msg::ControlPubSubType> control;
};

}  // namespace navrl::actors
