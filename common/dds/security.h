#pragma once
// DDS Security for navrl (OMG DDS Security 1.1 with Fast DDS' builtin plugins): PKI-DH
// authentication, Access-Permissions access control and AES-GCM-GMAC encryption.
//
// `navrl security init --out DIR` (init_security) writes, with OpenSSL:
//   DIR/ca_cert.pem, ca_key.pem    one CA (ECDSA P-256) for identities and permissions
//   DIR/governance.xml, .smime     the domain rules, signed by the CA: discovery and
//                                  liveliness encrypted, every topic's payload encrypted
//                                  (AES-GCM: encrypted and authenticated) and its submessages
//                                  signed, read and write access control on, and
//                                  unauthenticated participants refused
//   DIR/<identity>/cert.pem, key.pem, permissions.xml, permissions.smime
//                                  one identity per role (learner, actor_0..actor_{N-1},
//                                  actor, recorder, monitor) with its signed permissions:
//     learner   publishes weights and control; reads experience, depth, episode ends, status
//               (and weights and control, to notice a second learner on its run)
//     actor*    publishes experience, depth, episode ends, status; reads weights and control
//     recorder, monitor   read every navrl topic, publish nothing
// The private keys are written with mode 0600. Every identity is valid for `days` days.
//
// A participant is secured by dds.security = DIR (or `--security DIR` on any subcommand):
// apply_security() checks its identity's files (present, readable, not expired, issued by
// this DIR's CA) and sets the Fast DDS properties. A role that is not allowed what it asks
// for is refused by Fast DDS when the reader or writer is created (dds/endpoint.h says which).

#include <cstdint>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace navrl::dds {

class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SecurityInitOptions {
  std::string out_dir;
  int actors = 2;            // actor_0 .. actor_{actors-1}, plus the shared "actor"
  int days = 365;            // validity of the identities and permissions
  std::string run_id = "*";  // topics navrl/<run_id>/...: "*" = any run
  bool force = false;        // overwrite an existing directory's files
  std::int64_t now = 0;      // start of validity [Unix s]; 0 = the current time (tests)
};

// Writes the CA, governance and identities (see above); returns the identities written.
// Throws SecurityError if the directory already holds a CA and !force, or OpenSSL fails.
std::vector<std::string> init_security(const SecurityInitOptions& options);

// The identity a process uses: dds.security_identity if set, else `role`; an actor's
// "actor_<id>" falls back to the shared "actor" when DIR has no identity of that name.
std::string security_identity(const std::string& dir, const std::string& configured,
                              const std::string& role);

// Checks DIR/<identity> and sets the security properties on `qos`. Throws SecurityError
// naming the file and what is wrong: missing file, expired or not yet valid certificate or
// permissions, a certificate not issued by DIR's CA, a governance or permissions document
// not signed by it.
void apply_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& dir,
                    const std::string& identity);

}  // namespace navrl::dds
