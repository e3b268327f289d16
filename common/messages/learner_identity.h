#pragma once
// The learner that issued a control or weights sample (idl/control.idl, idl/weights.idl):
// its DDS participant GUID as text and an epoch chosen at its start. Without DDS Security
// anyone on the domain can publish for a run, so actors follow one learner by this identity
// (actors/learner_follower.h) and a learner notices another on its run id by it
// (learner/learner_endpoints.h).

#include <cstdint>
#include <string>
#include <tuple>

#include "control.h"
#include "weights.h"

namespace navrl::messages {

struct LearnerIdentity {
  std::string guid;         // e.g. "01.0f.3a.2b.55.12.00.00.01.00.00.00|0.0.1.c1"; "": none
  std::uint64_t epoch = 0;  // the learner's start, system clock [ns]; 0: none

  bool operator==(const LearnerIdentity& o) const { return guid == o.guid && epoch == o.epoch; }
  bool operator!=(const LearnerIdentity& o) const { return !(*this == o); }
  bool operator<(const LearnerIdentity& o) const {
    return std::tie(guid, epoch) < std::tie(o.guid, o.epoch);
  }
};

LearnerIdentity learner_of(const msg::Control& c);
LearnerIdentity learner_of(const msg::Weights& w);
void set_learner(msg::Control& c, const LearnerIdentity& id);
// Weights: call before sealing (the identity is part of the SHA-256, weights_codec.h).
void set_learner(msg::Weights& w, const LearnerIdentity& id);

// "<guid> epoch <epoch>"; "(no identity)" for samples that name none (older navrl versions,
// hand-made test samples).
std::string describe(const LearnerIdentity& id);

}  // namespace navrl::messages
