#include "dds/endpoint.h"

#include <algorithm>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/core/status/BaseStatus.hpp>
#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <thread>
#include <vector>

#include "util/stop.h"

namespace navrl::dds {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

namespace {
constexpr auto kPoll = std::chrono::milliseconds(20);
constexpr auto kGapBackoff = std::chrono::milliseconds(1);

// True when a sample can be taken now. get_unread_count() also counts samples received out of
// order that are not yet takeable, which would make waiters spin until the gap is repaired.
bool has_takeable(fdds::DataReader& reader) {
  fdds::SampleInfo info;
  return reader.get_first_untaken_info(&info) == ReturnCode::RETCODE_OK;
}

std::string retcode_text(const ReturnCode& rc) {
  switch (rc()) {
    case ReturnCode::RETCODE_OK:
      return "RETCODE_OK";
    case ReturnCode::RETCODE_ERROR:
      return "RETCODE_ERROR";
    case ReturnCode::RETCODE_TIMEOUT:
      return "RETCODE_TIMEOUT (history full, readers too slow)";
    case ReturnCode::RETCODE_OUT_OF_RESOURCES:
      return "RETCODE_OUT_OF_RESOURCES";
    case ReturnCode::RETCODE_NOT_ENABLED:
      return "RETCODE_NOT_ENABLED";
    case ReturnCode::RETCODE_BAD_PARAMETER:
      return "RETCODE_BAD_PARAMETER";
    case ReturnCode::RETCODE_PRECONDITION_NOT_MET:
      return "RETCODE_PRECONDITION_NOT_MET";
    default:
      return "RETCODE " + std::to_string(rc());
  }
}

// Polls `ready` until it holds, the timeout passes or a stop is requested.
template <class Ready>
bool poll_until(Ready ready, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!ready()) {
    if (stop_requested() || std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(kPoll);
  }
  return true;
}
// Why an endpoint could not be created; secured, the usual reason is the identity's
// permissions.
DdsError creation_error(const Participant& p, const char* what, const std::string& topic,
                        const char* action) {
  std::string msg = std::string("cannot create a DDS ") + what + " on '" + topic + "'";
  if (!p.security_identity().empty()) {
    msg += ": DDS Security identity '" + p.security_identity() + "' is not allowed to " + action +
           " (its permissions.xml)";
  }
  return DdsError(msg);
}

}  // namespace

WriterBase::WriterBase(Participant& p, TopicKind kind, const fdds::TypeSupport& type)
    : participant_(p), topic_name_(dds::topic_name(p.run_id(), kind)) {
  fdds::Topic& topic = p.topic(kind, type);
  writer_ = p.publisher().create_datawriter(&topic, writer_qos(kind, p.config()));
  if (!writer_) throw creation_error(p, "writer", topic_name_, "publish it");
}

WriterBase::~WriterBase() { participant_.publisher().delete_datawriter(writer_); }

int WriterBase::matched_readers() const {
  fdds::PublicationMatchedStatus status;
  writer_->get_publication_matched_status(status);
  return status.current_count;
}

bool WriterBase::wait_for_readers(int n, std::chrono::milliseconds timeout) const {
  return poll_until([&] { return matched_readers() >= n; }, timeout);
}

bool WriterBase::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!stop_requested()) {
    if (writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 20000000)) ==
        ReturnCode::RETCODE_OK) {
      return true;
    }
    if (std::chrono::steady_clock::now() >= until) return false;
  }
  return false;
}

bool WriterBase::write_untyped(void* sample) {
  // With a full KEEP_ALL history Fast DDS 2.9 returns RETCODE_TIMEOUT well before
  // max_blocking_time (measured here: after 3-30 ms instead of 1 s, once per ~64 writes at
  // full speed). A failed write adds nothing to the history, so retry until the configured
  // blocking time has really passed: write() blocks up to write_block_timeout_ms, as
  // documented, and backpressure never silently turns into lost experience.
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(participant_.config().write_block_timeout_ms);
  ReturnCode rc = writer_->write(sample, fdds::HANDLE_NIL);
  while (rc == ReturnCode::RETCODE_TIMEOUT && std::chrono::steady_clock::now() < until &&
         !stop_requested()) {
    rc = writer_->write(sample, fdds::HANDLE_NIL);
  }
  if (rc == ReturnCode::RETCODE_OK) {
    ++written_;
    return true;
  }
  ++failures_;
  last_error_ = retcode_text(rc);
  return false;
}

ReaderBase::ReaderBase(Participant& p, TopicKind kind, const fdds::TypeSupport& type)
    : participant_(p), topic_name_(dds::topic_name(p.run_id(), kind)) {
  fdds::Topic& topic = p.topic(kind, type);
  reader_ = p.subscriber().create_datareader(&topic, reader_qos(kind, p.config()));
  if (!reader_) throw creation_error(p, "reader", topic_name_, "subscribe to it");
}

ReaderBase::~ReaderBase() { participant_.subscriber().delete_datareader(reader_); }

int ReaderBase::matched_writers() const {
  fdds::SubscriptionMatchedStatus status;
  reader_->get_subscription_matched_status(status);
  return status.current_count;
}

bool ReaderBase::wait_for_writers(int n, std::chrono::milliseconds timeout) const {
  return poll_until([&] { return matched_writers() >= n; }, timeout);
}

bool ReaderBase::wait_for_data(std::chrono::milliseconds timeout) const {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!stop_requested()) {
    if (has_takeable(*reader_)) return true;
    const auto left = until - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0)) return false;
    const auto slice = std::min<std::chrono::nanoseconds>(left, kPoll);
    if (reader_->get_unread_count() > 0) {
      // Unread but not takeable yet (a reliability gap being repaired): the wait below would
      // return at once, so back off briefly instead of spinning.
      std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(slice, kGapBackoff));
      continue;
    }
    reader_->wait_for_unread_message(
        eprosima::fastrtps::Duration_t(0, static_cast<std::uint32_t>(slice.count())));
  }
  return false;
}

std::uint64_t ReaderBase::lost_samples() const {
  fdds::SampleLostStatus status;
  reader_->get_sample_lost_status(status);
  return static_cast<std::uint64_t>(status.total_count);
}

bool ReaderBase::take_untyped(void* sample, fdds::SampleInfo* info) {
  fdds::SampleInfo local;
  fdds::SampleInfo& i = info ? *info : local;
  while (reader_->take_next_sample(sample, &i) == ReturnCode::RETCODE_OK) {
    if (i.valid_data) return true;
  }
  return false;
}

struct ReaderWaitSet::Impl {
  fdds::WaitSet waitset;
  std::vector<ReaderBase*> readers;
};

ReaderWaitSet::ReaderWaitSet() : impl_(new Impl) {}

ReaderWaitSet::~ReaderWaitSet() {
  for (ReaderBase* r : impl_->readers) {
    impl_->waitset.detach_condition(r->reader_->get_statuscondition());
  }
  delete impl_;
}

void ReaderWaitSet::add(ReaderBase& reader) {
  fdds::StatusCondition& condition = reader.reader_->get_statuscondition();
  condition.set_enabled_statuses(fdds::StatusMask::data_available());
  impl_->waitset.attach_condition(condition);
  impl_->readers.push_back(&reader);
}

bool ReaderWaitSet::wait(std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!stop_requested()) {
    for (ReaderBase* r : impl_->readers) {
      if (has_takeable(*r->reader_)) return true;
    }
    const auto left = until - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0)) return false;
    const auto slice = std::min<std::chrono::nanoseconds>(left, kPoll);
    bool gap = false;
    for (ReaderBase* r : impl_->readers) gap |= r->reader_->get_unread_count() > 0;
    if (gap) {  // as in ReaderBase::wait_for_data
      std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(slice, kGapBackoff));
      continue;
    }
    fdds::ConditionSeq active;
    impl_->waitset.wait(
        active, eprosima::fastrtps::Duration_t(0, static_cast<std::uint32_t>(slice.count())));
  }
  return false;
}

}  // namespace navrl::dds
