#pragma once
// Typed RAII DDS endpoints: Writer<PubSubType> and Reader<PubSubType> on one of the navrl
// topics, with the QoS of dds/topics.h. Waits are interruptible (util/stop.h); write()
// results are always checked and counted. Destroy endpoints before their Participant.

#include <chrono>
#include <cstdint>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <string>

#include "dds/participant.h"

namespace navrl::dds {

// Untyped parts, implemented once in endpoint.cpp.
class WriterBase {
 public:
  WriterBase(Participant& p, TopicKind kind, const eprosima::fastdds::dds::TypeSupport& type);
  ~WriterBase();
  WriterBase(const WriterBase&) = delete;
  WriterBase& operator=(const WriterBase&) = delete;

  int matched_readers() const;
  // Waits until at least n readers are matched; false on timeout or stop request.
  bool wait_for_readers(int n, std::chrono::milliseconds timeout) const;
  // Waits until every matched reliable reader acknowledged every sample written so far.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;
  std::uint64_t written() const { return written_; }
  std::uint64_t write_failures() const { return failures_; }
  // Text of the last failed write's return code, e.g. "RETCODE_TIMEOUT".
  const std::string& last_error() const { return last_error_; }
  const std::string& topic_name() const { return topic_name_; }

 protected:
  bool write_untyped(void* sample);

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::string topic_name_;
  std::uint64_t written_ = 0;
  std::uint64_t failures_ = 0;
  std::string last_error_;
};

class ReaderBase {
 public:
  friend class ReaderWaitSet;
  ReaderBase(Participant& p, TopicKind kind, const eprosima::fastdds::dds::TypeSupport& type);
  ~ReaderBase();
  ReaderBase(const ReaderBase&) = delete;
  ReaderBase& operator=(const ReaderBase&) = delete;

  int matched_writers() const;
  bool wait_for_writers(int n, std::chrono::milliseconds timeout) const;
  // Waits for an unread sample; false on timeout or stop request.
  bool wait_for_data(std::chrono::milliseconds timeout) const;
  // Samples DDS reports lost (reliable topics: only those dropped by KEEP_LAST histories).
  std::uint64_t lost_samples() const;
  const std::string& topic_name() const { return topic_name_; }

 protected:
  // Takes the next valid sample into `sample`; skips disposal/unregistration notices.
  bool take_untyped(void* sample, eprosima::fastdds::dds::SampleInfo* info);

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::string topic_name_;
};

// Blocks until any of several readers has data (a Fast DDS WaitSet on DATA_AVAILABLE),
// so one thread can serve many topics without polling delays.
class ReaderWaitSet {
 public:
  ReaderWaitSet();
  ~ReaderWaitSet();
  ReaderWaitSet(const ReaderWaitSet&) = delete;
  ReaderWaitSet& operator=(const ReaderWaitSet&) = delete;
  void add(ReaderBase& reader);
  // False on timeout or stop request.
  bool wait(std::chrono::milliseconds timeout);

 private:
  struct Impl;
  Impl* impl_;
};

template <class PubSubType>
class Writer : public WriterBase {
 public:
  using Message = typename PubSubType::type;
  Writer(Participant& p, TopicKind kind)
      : WriterBase(p, kind, eprosima::fastdds::dds::TypeSupport(new PubSubType())) {}
  // False when DDS did not accept the sample (e.g. a full history past the blocking time).
  bool write(const Message& m) { return write_untyped(const_cast<Message*>(&m)); }
};

template <class PubSubType>
class Reader : public ReaderBase {
 public:
  using Message = typename PubSubType::type;
  Reader(Participant& p, TopicKind kind)
      : ReaderBase(p, kind, eprosima::fastdds::dds::TypeSupport(new PubSubType())) {}
  bool take(Message& out, eprosima::fastdds::dds::SampleInfo* info = nullptr) {
    return take_untyped(&out, info);
  }
};

}  // namespace navrl::dds
