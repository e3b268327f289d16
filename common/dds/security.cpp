#include "dds/security.h"

#include <fcntl.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <regex>
#include <sstream>

namespace navrl::dds {
namespace {

namespace fs = std::filesystem;

// --- RAII over the OpenSSL objects used here ----------------------------------------------
struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(BIO* p) const { BIO_free_all(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(X509_STORE* p) const { X509_STORE_free(p); }
};
using Key = std::unique_ptr<EVP_PKEY, Free>;
using Cert = std::unique_ptr<X509, Free>;
using Bio = std::unique_ptr<BIO, Free>;
using Pkcs7 = std::unique_ptr<PKCS7, Free>;
using Store = std::unique_ptr<X509_STORE, Free>;

[[noreturn]] void fail(const std::string& what) {
  std::string detail;
  if (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    detail = std::string(" (OpenSSL: ") + buf + ")";
  }
  ERR_clear_error();
  throw SecurityError("security: " + what + detail);
}

const char* kTopics[] = {"experience",  "depth",        "weights",
                         "episode_end", "actor_status", "control"};

// --- writing -----------------------------------------------------------------------------

Key new_key() {
  Key k(EVP_EC_gen("P-256"));
  if (!k) fail("cannot generate an ECDSA P-256 key");
  return k;
}

// A v3 certificate for `key` named O=navrl, CN=cn, signed by issuer (self-signed if null).
Cert make_cert(EVP_PKEY* key, const std::string& cn, X509* issuer, EVP_PKEY* issuer_key,
               std::time_t from, int days, long serial, bool ca) {
  Cert x(X509_new());
  if (!x) fail("X509_new failed");
  X509_set_version(x.get(), 2);
  ASN1_INTEGER_set(X509_get_serialNumber(x.get()), serial);
  X509_time_adj_ex(X509_getm_notBefore(x.get()), 0, -3600, &from);  // an hour of clock skew
  X509_time_adj_ex(X509_getm_notAfter(x.get()), days, 0, &from);
  X509_set_pubkey(x.get(), key);
  X509_NAME* name = X509_get_subject_name(x.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("navrl"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(x.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer ? issuer : x.get(), x.get(), nullptr, nullptr, 0);
  const std::pair<int, const char*> exts[] = {
      {NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE"},
      {NID_key_usage, ca ? "critical,keyCertSign,cRLSign,digitalSignature"
                         : "critical,digitalSignature,keyAgreement"}};
  for (const auto& [nid, value] : exts) {
    X509_EXTENSION* e = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
    if (!e) fail("cannot build certificate extension " + std::string(value));
    X509_add_ext(x.get(), e, -1);
    X509_EXTENSION_free(e);
  }
  if (!X509_sign(x.get(), issuer_key ? issuer_key : key, EVP_sha256())) fail("X509_sign failed");
  return x;
}

void write_pem_cert(const fs::path& path, X509* cert) {
  Bio out(BIO_new_file(path.c_str(), "w"));
  if (!out || !PEM_write_bio_X509(out.get(), cert)) fail("cannot write " + path.string());
}

void write_pem_key(const fs::path& path, EVP_PKEY* key) {
  // Owner-only from the start: create with 0600, then write.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) fail("cannot create " + path.string());
  ::fchmod(fd, 0600);
  FILE* f = ::fdopen(fd, "w");
  if (!f) {
    ::close(fd);
    fail("cannot open " + path.string());
  }
  Bio out(BIO_new_fp(f, BIO_CLOSE));
  if (!out || !PEM_write_bio_PrivateKey(out.get(), key, nullptr, nullptr, 0, nullptr, nullptr)) {
    fail("cannot write " + path.string());
  }
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) fail("cannot write " + path.string());
}

// S/MIME signature of `text` by the CA, as `openssl smime -sign -text` writes it (what
// Fast DDS' Access-Permissions plugin verifies).
void write_smime(const fs::path& path, const std::string& text, X509* ca, EVP_PKEY* ca_key) {
  const int flags = PKCS7_DETACHED | PKCS7_TEXT;
  Bio in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Pkcs7 p7(PKCS7_sign(ca, ca_key, nullptr, in.get(), flags));
  if (!p7) fail("cannot sign " + path.string());
  Bio again(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Bio out(BIO_new_file(path.c_str(), "w"));
  if (!out || !SMIME_write_PKCS7(out.get(), p7.get(), again.get(), flags)) {
    fail("cannot write " + path.string());
  }
}

std::string rfc2253_subject(X509* cert) {
  Bio b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long n = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string iso_utc(std::time_t t) {
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string governance_xml() {
  std::ostringstream x;
  x << R"(<?xml version="1.0" encoding="utf-8"?>
<!-- navrl DDS Security governance (navrl security init): every navrl domain protected. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="omg_shared_ca_domain_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
  return x.str();
}

struct RoleRules {
  std::vector<std::string> publish, subscribe;
};

RoleRules rules_for(const std::string& identity) {
  // The learner also reads weights and control: it reports any other learner on its run.
  if (identity == "learner") {
    return {{"weights", "control"},
            {"experience", "depth", "episode_end", "actor_status", "weights", "control"}};
  }
  if (identity.rfind("actor", 0) == 0)
    return {{"experience", "depth", "episode_end", "actor_status"}, {"weights", "control"}};
  return {{}, {std::begin(kTopics), std::end(kTopics)}};  // recorder, monitor
}

std::string permissions_xml(const std::string& identity, const std::string& subject,
                            const std::string& run_id, std::time_t from, std::time_t to) {
  const RoleRules r = rules_for(identity);
  auto topics = [&](const std::vector<std::string>& list) {
    std::string t;
    for (const std::string& s : list)
      t += "          <topic>navrl/" + run_id + "/" + s + "</topic>\n";
    return t;
  };
  std::ostringstream x;
  x << R"(<?xml version="1.0" encoding="utf-8"?>
<!-- navrl DDS Security permissions of identity ')"
    << identity << R"(' (navrl security init). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="navrl_)"
    << identity << R"(">
      <subject_name>)"
    << subject << R"(</subject_name>
      <validity>
        <not_before>)"
    << iso_utc(from) << R"(</not_before>
        <not_after>)"
    << iso_utc(to) << R"(</not_after>
      </validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
)";
  if (!r.publish.empty())
    x << "        <publish>\n          <topics>\n"
      << topics(r.publish) << "          </topics>\n        </publish>\n";
  if (!r.subscribe.empty())
    x << "        <subscribe>\n          <topics>\n"
      << topics(r.subscribe) << "          </topics>\n        </subscribe>\n";
  x << R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return x.str();
}

// --- reading and checking ------------------------------------------------------------------

Cert read_cert(const fs::path& path, const std::string& what) {
  if (!fs::is_regular_file(path)) {
    throw SecurityError("security: " + what + " '" + path.string() +
                        "' is missing; expected a directory made by `navrl security init`");
  }
  Bio in(BIO_new_file(path.c_str(), "r"));
  Cert c(in ? PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!c) fail(what + " '" + path.string() + "' is not a PEM certificate");
  return c;
}

void require_file(const fs::path& path, const std::string& what) {
  if (!fs::is_regular_file(path)) {
    throw SecurityError("security: " + what + " '" + path.string() +
                        "' is missing; expected a directory made by `navrl security init`");
  }
  if (::access(path.c_str(), R_OK) != 0) {
    throw SecurityError("security: " + what + " '" + path.string() + "' is not readable");
  }
}

void check_validity(X509* cert, const fs::path& path) {
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) < 0) {
    throw SecurityError("security: certificate '" + path.string() +
                        "' has expired; make new identities with `navrl security init --force`");
  }
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) > 0) {
    throw SecurityError("security: certificate '" + path.string() +
                        "' is not valid yet (check the clock)");
  }
}

// The document inside an S/MIME file, verified against the CA.
std::string verify_smime(const fs::path& path, X509* ca, const std::string& what) {
  require_file(path, what);
  Bio in(BIO_new_file(path.c_str(), "r"));
  BIO* content = nullptr;
  Pkcs7 p7(in ? SMIME_read_PKCS7(in.get(), &content) : nullptr);
  Bio content_owner(content);
  if (!p7) fail(what + " '" + path.string() + "' is not an S/MIME signed document");
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    fail(what + " '" + path.string() + "' is not signed by this directory's CA");
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::time_t parse_iso_utc(const std::string& s) {
  std::tm tm{};
  std::istringstream in(s);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%S");
  if (in.fail()) return 0;
  return timegm(&tm);
}

}  // namespace

std::vector<std::string> init_security(const SecurityInitOptions& o) {
  if (o.out_dir.empty()) throw SecurityError("security init: --out DIR is required");
  if (o.actors < 0 || o.actors > 1024) {
    throw SecurityError("security init: --actors " + std::to_string(o.actors) +
                        " is out of range; expected 0-1024");
  }
  if (o.days < 1 || o.days > 36500) {
    throw SecurityError("security init: --days " + std::to_string(o.days) +
                        " is out of range; expected 1-36500");
  }
  const fs::path dir(o.out_dir);
  if (fs::exists(dir / "ca_cert.pem") && !o.force) {
    throw SecurityError("security init: '" + dir.string() +
                        "' already holds a CA; use --force to replace every file in it");
  }
  fs::create_directories(dir);
  const std::time_t now = o.now ? static_cast<std::time_t>(o.now) : std::time(nullptr);
  const Key ca_key = new_key();
  const Cert ca = make_cert(ca_key.get(), "navrl CA", nullptr, nullptr, now, o.days, 1, true);
  write_pem_cert(dir / "ca_cert.pem", ca.get());
  write_pem_key(dir / "ca_key.pem", ca_key.get());
  write_text(dir / "governance.xml", governance_xml());
  write_smime(dir / "governance.smime", governance_xml(), ca.get(), ca_key.get());

  std::vector<std::string> ids{"learner", "actor", "recorder", "monitor"};
  for (int i = 0; i < o.actors; ++i) ids.push_back("actor_" + std::to_string(i));
  long serial = 2;
  for (const std::string& id : ids) {
    fs::create_directories(dir / id);
    const Key key = new_key();
    const Cert cert =
        make_cert(key.get(), "navrl-" + id, ca.get(), ca_key.get(), now, o.days, serial++, false);
    write_pem_cert(dir / id / "cert.pem", cert.get());
    write_pem_key(dir / id / "key.pem", key.get());
    const std::string perms = permissions_xml(id, rfc2253_subject(cert.get()), o.run_id, now - 3600,
                                              now + static_cast<std::time_t>(o.days) * 86400);
    write_text(dir / id / "permissions.xml", perms);
    write_smime(dir / id / "permissions.smime", perms, ca.get(), ca_key.get());
  }
  return ids;
}

std::string security_identity(const std::string& dir, const std::string& configured,
                              const std::string& role) {
  if (!configured.empty()) return configured;
  if (role.rfind("actor_", 0) == 0 && !fs::exists(fs::path(dir) / role / "cert.pem"))
    return "actor";
  return role;
}

void apply_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& dir,
                    const std::string& identity) {
  const fs::path d = fs::absolute(dir);
  if (!fs::is_directory(d)) {
    throw SecurityError("security: dds.security '" + dir +
                        "' is not a directory; expected one made by `navrl security init`");
  }
  const fs::path id = d / identity;
  if (!fs::is_directory(id)) {
    throw SecurityError("security: '" + dir + "' has no identity '" + identity +
                        "'; expected one of the directories `navrl security init` wrote "
                        "(learner, actor, actor_<id>, recorder, monitor)");
  }
  const Cert ca = read_cert(d / "ca_cert.pem", "CA certificate");
  check_validity(ca.get(), d / "ca_cert.pem");
  const Cert cert = read_cert(id / "cert.pem", "identity certificate");
  check_validity(cert.get(), id / "cert.pem");
  Key ca_pub(X509_get_pubkey(ca.get()));
  if (X509_verify(cert.get(), ca_pub.get()) != 1) {
    ERR_clear_error();
    throw SecurityError("security: certificate '" + (id / "cert.pem").string() +
                        "' was not issued by this directory's CA ('" +
                        (d / "ca_cert.pem").string() + "')");
  }
  require_file(id / "key.pem", "private key");
  verify_smime(d / "governance.smime", ca.get(), "governance");
  const std::string perms = verify_smime(id / "permissions.smime", ca.get(), "permissions");
  std::smatch m;
  if (std::regex_search(perms, m, std::regex("<not_after>([^<]+)</not_after>"))) {
    const std::time_t end = parse_iso_utc(m[1].str());
    if (end != 0 && end < std::time(nullptr)) {
      throw SecurityError("security: permissions '" + (id / "permissions.smime").string() +
                          "' expired on " + m[1].str() + " UTC");
    }
  }
  auto file = [](const fs::path& p) { return "file://" + p.string(); };
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(d / "ca_cert.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(id / "cert.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(id / "key.pem"));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                     file(d / "ca_cert.pem"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance",
                     file(d / "governance.smime"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions",
                     file(id / "permissions.smime"));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace navrl::dds
