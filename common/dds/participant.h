#pragma once
// RAII owner of one DDS domain participant with its publisher, subscriber, registered types
// and topics. Endpoints (dds/endpoint.h) borrow it and must be destroyed before it.
//
// Transport profile (DdsConfig::profile):
//   local      deploy/dds/local.xml, compiled into the binary: UDPv4 with 4 MiB socket
//              buffers, no shared memory (robust to SIGKILLed peers; see the file).
//   multihost  deploy/dds/multihost.xml, compiled in: UDPv4 only, discovery server client.
//   builtin    Fast DDS' library defaults (UDPv4 + 512 KiB SHM), for comparison.
//   FILE.xml   any Fast DDS profiles file; participant_profile names the profile to use.
// DdsConfig::discovery = "host:port" makes the participant a client of that
// fast-discovery-server (server id 0), whatever the profile.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <stdexcept>
#include <string>

#include "config/config.h"
#include "dds/topics.h"

namespace navrl::dds {

// A DDS entity could not be created or configured. Thrown at setup only.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Participant {
 public:
  // `role` names the DDS Security identity this process uses when dds.security is set
  // (dds/security.h): learner, actor_<id>, recorder, monitor.
  Participant(const RunConfig& run, const DdsConfig& dds, const std::string& role = "monitor");
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant& get() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }
  // The topic of `kind` for this run, registering `type` on first use.
  eprosima::fastdds::dds::Topic& topic(TopicKind kind,
                                       const eprosima::fastdds::dds::TypeSupport& type);

  const std::string& run_id() const { return run_id_; }
  const DdsConfig& config() const { return config_; }
  // e.g. "profile local (UDPv4), domain 0".
  const std::string& description() const { return description_; }
  const std::string& security_identity() const { return security_identity_; }  // "": unsecured

 private:
  std::string run_id_;
  DdsConfig config_;
  std::string description_;
  std::string security_identity_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<TopicKind, eprosima::fastdds::dds::Topic*> topics_;
};

// The embedded XML of the named profiles ("local", "multihost"); throws for other names.
const std::string& embedded_profile_xml(const std::string& name);

}  // namespace navrl::dds
