// The actor side of dds_two_process_test: a separate process that joins the run late,
// must receive the newest weights (TRANSIENT_LOCAL), then streams N experience chunks whose
// content is a known function of their sequence number.
//
// usage: navrl_test_actor_peer RUN_ID PROFILE NUM_CHUNKS
// stdout: "WEIGHTS <version> <sha256 hex>" then "SENT <n> FAILURES <k>".
#include <iostream>
#include <string>

#include "actors/actor_endpoints.h"
#include "messages/experience_layout.h"
#include "messages/weights_codec.h"

namespace {

// Chunk content for sequence s: obs[i] = s + i * 1e-3 (shared with the test).
void fill_chunk(navrl::msg::ExperienceChunkV2& c, std::uint64_t s) {
  for (std::size_t i = 0; i < c.obs().size(); ++i) {
    c.obs()[i] = static_cast<float>(s) + static_cast<float>(i % 1000) * 1e-3f;
  }
  for (std::size_t i = 0; i < c.reward().size(); ++i) c.reward()[i] = static_cast<float>(s % 7);
  c.sequence_number(s);
  navrl::messages::seal_chunk(c);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace navrl;
  if (argc != 4) {
    std::cerr << "usage: navrl_test_actor_peer RUN_ID PROFILE NUM_CHUNKS\n";
    return 2;
  }
  RunConfig run;
  run.run_id = argv[1];
  DdsConfig dds_config;
  dds_config.profile = argv[2];
  const int n = std::stoi(argv[3]);

  navrl::dds::Participant participant(run, dds_config);
  actors::ActorEndpoints endpoints(participant);

  messages::WeightsExpectation expect;
  expect.run_id = run.run_id;
  expect.kind = msg::POLICY;
  expect.architecture = "test/6MB";
  messages::WeightsSlot slot(expect);
  if (!endpoints.weights.wait_for_data(std::chrono::seconds(30))) {
    std::cerr << "actor peer: no weights within 30 s\n";
    return 1;
  }
  msg::Weights w;
  while (endpoints.weights.take(w)) {
    if (slot.offer(std::move(w)) == messages::WeightsSlot::Offer::kRejected) {
      std::cerr << "actor peer: rejected weights: " << slot.last_error() << "\n";
      return 1;
    }
  }
  std::cout << "WEIGHTS " << slot.version() << ' ' << to_hex(slot.current().sha256()) << std::endl;

  if (!endpoints.experience.wait_for_readers(1, std::chrono::seconds(30))) return 1;
  msg::ExperienceChunkV2 chunk;
  messages::resize_chunk(chunk, messages::ChunkShape{8, 64, 77, 3});
  chunk.run_id(run.run_id);
  chunk.actor_id(1);
  chunk.policy_version(slot.version());
  for (int s = 0; s < n; ++s) {
    fill_chunk(chunk, static_cast<std::uint64_t>(s));
    while (!endpoints.experience.write(chunk)) {
      // A full history past the blocking time: the learner is slow. Retry, as an actor does.
      std::cerr << "actor peer: write retry: " << endpoints.experience.last_error() << "\n";
    }
  }
  endpoints.experience.wait_for_acknowledgments(std::chrono::seconds(60));
  std::cout << "SENT " << n << " FAILURES " << endpoints.experience.write_failures() << std::endl;
  return 0;
}
