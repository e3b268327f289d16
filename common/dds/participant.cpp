#include "dds/participant.h"

#include <arpa/inet.h>
#include <netdb.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

#include "dds/security.h"

namespace navrl::dds {
namespace generated {
extern const std::string kLocalProfileXml;
extern const std::string kMultihostProfileXml;
}  // namespace generated

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;

const std::string& embedded_profile_xml(const std::string& name) {
  if (name == "local") return generated::kLocalProfileXml;
  if (name == "multihost") return generated::kMultihostProfileXml;
  throw DdsError("no embedded DDS profile named '" + name + "'; expected local or multihost");
}

namespace {

// The participant profile a file marks is_default_profile="true", or "".
std::string default_profile_name(const std::string& xml) {
  static const std::regex re(
      R"re(<participant\s+profile_name\s*=\s*"([^"]+)"\s+is_default_profile\s*=\s*"true")re");
  std::smatch m;
  return std::regex_search(xml, m, re) ? m[1].str() : std::string();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DdsError("cannot open DDS profiles file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Loads an XML document into the factory once per process (the factory is a singleton).
void load_xml_once(const std::string& key, const std::string& xml, bool from_file) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(key)) return;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const auto rc = from_file ? factory->load_XML_profiles_file(key)
                            : factory->load_XML_profiles_string(xml.c_str(), xml.size());
  if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw DdsError("Fast DDS rejected the XML profiles " +
                   (from_file ? "file '" + key + "'" : "'" + key + "' (embedded)") +
                   "; check it against the Fast DDS 2.9 XML schema");
  }
  loaded.insert(key);
}

// "host:port" -> a UDPv4 locator; host may be a name (e.g. a Kubernetes Service).
frtps::Locator_t resolve_udpv4(const std::string& host_port) {
  const auto colon = host_port.rfind(':');
  const std::string host = host_port.substr(0, colon);
  const int port = std::stoi(host_port.substr(colon + 1));
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &res) != 0 || !res) {
    throw DdsError("dds.discovery: cannot resolve host '" + host + "' to an IPv4 address");
  }
  char ip[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr, ip, sizeof ip);
  freeaddrinfo(res);
  frtps::Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, ip);
  loc.port = static_cast<std::uint32_t>(port);
  return loc;
}

// Makes the participant a discovery-server client of server id 0 at `host_port`.
void use_discovery_server(fdds::DomainParticipantQos& qos, const std::string& host_port) {
  frtps::RemoteServerAttributes server;
  if (!server.ReadguidPrefix(eprosima::fastdds::rtps::DEFAULT_ROS2_SERVER_GUIDPREFIX)) {
    throw DdsError("internal: cannot parse the default discovery server prefix");
  }
  server.metatrafficUnicastLocatorList.push_back(resolve_udpv4(host_port));
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol = frtps::DiscoveryProtocol_t::CLIENT;
  discovery.m_DiscoveryServers.clear();
  discovery.m_DiscoveryServers.push_back(server);
}

fdds::DomainParticipantQos participant_qos(const DdsConfig& cfg, std::string& description) {
  fdds::DomainParticipantQos qos;  // library defaults (not any XML default profile)
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  std::string xml_key, xml, profile = cfg.participant_profile;
  bool from_file = false;
  if (cfg.profile == "builtin") {
    description = "profile builtin (Fast DDS defaults: UDPv4 + 512 KiB SHM)";
  } else {
    if (cfg.profile == "local" || cfg.profile == "multihost") {
      xml_key = cfg.profile;
      xml = embedded_profile_xml(cfg.profile);
      description = cfg.profile == "local" ? "profile local (UDPv4)"
                                           : "profile multihost (UDPv4 + discovery server)";
    } else {
      xml_key = cfg.profile;
      xml = read_file(cfg.profile);
      from_file = true;
      description = "profile file " + cfg.profile;
    }
    if (profile.empty()) profile = default_profile_name(xml);
    if (profile.empty()) {
      throw DdsError("DDS profiles '" + xml_key +
                     "' mark no participant profile is_default_profile=\"true\"; name one "
                     "with dds.participant_profile");
    }
    load_xml_once(xml_key, xml, from_file);
    if (factory->get_participant_qos_from_profile(profile, qos) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw DdsError("DDS profiles '" + xml_key + "' have no participant profile '" + profile +
                     "'");
    }
    description += " [" + profile + "]";
  }
  if (!cfg.discovery.empty()) {
    use_discovery_server(qos, cfg.discovery);
    description += ", discovery server " + cfg.discovery;
  }
  description += ", domain " + std::to_string(cfg.domain_id);
  return qos;
}

}  // namespace

Participant::Participant(const RunConfig& run, const DdsConfig& dds, const std::string& role)
    : run_id_(run.run_id), config_(dds) {
  fdds::DomainParticipantQos qos = participant_qos(dds, description_);
  if (!dds.security.empty()) {
    security_identity_ = dds::security_identity(dds.security, dds.security_identity, role);
    apply_security(qos, dds.security, security_identity_);  // throws SecurityError
    description_ += ", DDS Security as '" + security_identity_ + "'";
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(dds.domain_id), qos);
  if (!participant_) {
    if (!dds.security.empty()) {
      throw DdsError("cannot create a secured DDS participant (" + description_ +
                     "): Fast DDS refused the identity or its permissions (see its log above)");
    }
    throw DdsError("cannot create a DDS participant (" + description_ +
                   "); a stale shared-memory segment? try 'fastdds shm clean'");
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create the DDS publisher/subscriber (" + description_ + ")");
  }
}

Participant::~Participant() {
  // Endpoints are destroyed before the participant; this also removes anything left.
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic& Participant::topic(TopicKind kind, const fdds::TypeSupport& type) {
  if (auto it = topics_.find(kind); it != topics_.end()) return *it->second;
  fdds::TypeSupport registered = type;
  if (registered.register_type(participant_) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot register DDS type '" + std::string(type.get_type_name()) + "'");
  }
  const std::string name = topic_name(run_id_, kind);
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError("cannot create DDS topic '" + name + "'");
  topics_[kind] = t;
  return *t;
}

}  // namespace navrl::dds
