#include "messages/learner_identity.h"

namespace navrl::messages {

LearnerIdentity learner_of(const msg::Control& c) { return {c.learner_guid(), c.learner_epoch()}; }

LearnerIdentity learner_of(const msg::Weights& w) { return {w.learner_guid(), w.learner_epoch()}; }

void set_learner(msg::Control& c, const LearnerIdentity& id) {
  c.learner_guid(id.guid);
  c.learner_epoch(id.epoch);
}

void set_learner(msg::Weights& w, const LearnerIdentity& id) {
  w.learner_guid(id.guid);
  w.learner_epoch(id.epoch);
}

std::string describe(const LearnerIdentity& id) {
  if (id.guid.empty() && id.epoch == 0) return "(no identity)";
  return (id.guid.empty() ? std::string("(no guid)") : id.guid) + " epoch " +
         std::to_string(id.epoch);
}

}  // namespace navrl::messages
