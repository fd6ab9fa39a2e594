#include "common/security/identity.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "common/service/clock.h"

namespace stewart::security {
namespace {

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using BioPtr = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

// A file's bytes, or the reason it cannot be read.
bool ReadAll(const std::string& path, std::string* out, std::string* why) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *why = std::strerror(errno);
    return false;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  *out = ss.str();
  if (out->empty()) {
    *why = "empty file";
    return false;
  }
  return true;
}

BioPtr MemoryBio(const std::string& bytes) {
  return BioPtr(BIO_new_mem_buf(bytes.data(), static_cast<int>(bytes.size())));
}

std::string OpenSslError() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "no detail";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof(buf));
  return buf;
}

std::string TimeText(const ASN1_TIME* t) {
  std::tm tm{};
  if (t == nullptr || ASN1_TIME_to_tm(t, &tm) != 1) return "?";
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

std::string TimeText(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

// A PEM certificate valid at `now`; "" or the problem, naming `what` and the file.
std::string LoadCertificate(const std::string& what, const std::string& path, std::time_t now,
                            X509Ptr* out) {
  std::string bytes, why;
  if (!ReadAll(path, &bytes, &why)) return what + " " + path + ": cannot read (" + why + ")";
  BioPtr bio = MemoryBio(bytes);
  out->reset(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!*out) return what + " " + path + ": not a PEM certificate (" + OpenSslError() + ")";
  const ASN1_TIME* not_before = X509_get0_notBefore(out->get());
  const ASN1_TIME* not_after = X509_get0_notAfter(out->get());
  std::time_t t = now;
  if (X509_cmp_time(not_before, &t) > 0) {
    return what + " " + path + " is not valid before " + TimeText(not_before) + " (now " +
           TimeText(now) + ")";
  }
  if (X509_cmp_time(not_after, &t) < 0) {
    return what + " " + path + " expired on " + TimeText(not_after) + " (now " + TimeText(now) +
           ")";
  }
  return "";
}

StorePtr TrustStore(X509* ca, std::time_t now) {
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), now);
  return store;
}

// Verifies `cert` against the CA alone; "" or OpenSSL's reason.
std::string VerifyChain(X509* cert, X509* ca, std::time_t now) {
  StorePtr store = TrustStore(ca, now);
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  if (X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr) != 1) return OpenSslError();
  if (X509_verify_cert(ctx.get()) == 1) return "";
  return X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()));
}

// The content of an S/MIME document signed by `ca`; "" in *why when fine.
std::string VerifiedContent(const std::string& what, const std::string& path, X509* ca,
                            const std::string& ca_path, std::time_t now, std::string* why) {
  std::string bytes, read_why;
  if (!ReadAll(path, &bytes, &read_why)) {
    *why = what + " " + path + ": cannot read (" + read_why + ")";
    return "";
  }
  BioPtr in = MemoryBio(bytes);
  BIO* content_raw = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(in.get(), &content_raw));
  BioPtr content(content_raw);
  if (!p7) {
    *why = what + " " + path + ": not an S/MIME signed document (" + OpenSslError() + ")";
    return "";
  }
  StorePtr store = TrustStore(ca, now);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    *why = what + " " + path + " is not signed by the permissions CA " + ca_path + " (" +
           OpenSslError() + ")";
    return "";
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  why->clear();
  return std::string(data, static_cast<size_t>(std::max(0L, n)));
}

// "CN=a, O=b" and "O=b,CN=a" name the same subject: compared as sorted, trimmed K=V pairs.
std::vector<std::string> DnParts(const std::string& dn) {
  std::vector<std::string> parts;
  std::string cur;
  auto flush = [&] {
    std::string p;
    for (char c : cur) {
      if (!std::isspace(static_cast<unsigned char>(c))) p += c;
    }
    if (!p.empty()) parts.push_back(p);
    cur.clear();
  };
  for (char c : dn) {
    if (c == ',' || c == '/') {
      flush();
    } else {
      cur += c;
    }
  }
  flush();
  std::sort(parts.begin(), parts.end());
  return parts;
}

std::string Between(const std::string& s, const std::string& open, const std::string& close,
                    size_t from, size_t* end) {
  const size_t a = s.find(open, from);
  if (a == std::string::npos) return "";
  const size_t b = s.find(close, a + open.size());
  if (b == std::string::npos) return "";
  if (end != nullptr) *end = b + close.size();
  return s.substr(a + open.size(), b - a - open.size());
}

bool ParseXmlTime(const std::string& text, std::time_t* out) {
  std::tm tm{};
  if (std::sscanf(text.c_str(), "%d-%d-%dT%d:%d:%d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                  &tm.tm_hour, &tm.tm_min, &tm.tm_sec) != 6) {
    return false;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  *out = timegm(&tm);
  return true;
}

// The grant of `subject` in the permissions XML, checked for validity at `now`.
std::string CheckGrant(const std::string& path, const std::string& xml, const std::string& subject,
                       std::time_t now) {
  const std::vector<std::string> want = DnParts(subject);
  size_t pos = 0;
  for (;;) {
    size_t end = 0;
    const std::string grant = Between(xml, "<grant", "</grant>", pos, &end);
    if (grant.empty()) break;
    pos = end;
    if (DnParts(Between(grant, "<subject_name>", "</subject_name>", 0, nullptr)) != want) continue;
    std::time_t from = 0, to = 0;
    const std::string nb = Between(grant, "<not_before>", "</not_before>", 0, nullptr);
    const std::string na = Between(grant, "<not_after>", "</not_after>", 0, nullptr);
    if (!ParseXmlTime(nb, &from) || !ParseXmlTime(na, &to)) {
      return "permissions " + path + ": the grant of " + subject + " has no valid <validity>";
    }
    if (now < from) {
      return "permissions " + path + ": the grant of " + subject + " is not valid before " + nb +
             " UTC";
    }
    if (now > to) {
      return "permissions " + path + ": the grant of " + subject + " expired on " + na + " UTC";
    }
    return "";
  }
  return "permissions " + path + " grant nothing to " + subject +
         " (the identity certificate's subject)";
}

}  // namespace

dds::SecurityFiles IdentityFiles(const std::string& dir, const std::string& name) {
  dds::SecurityFiles f;
  f.identity_ca = dir + "/identity_ca.pem";
  f.permissions_ca = dir + "/permissions_ca.pem";
  f.governance = dir + "/governance.p7s";
  const std::string id = dir + "/identities/" + name + "/";
  f.identity_certificate = id + "cert.pem";
  f.private_key = id + "key.pem";
  f.permissions = id + "permissions.p7s";
  return f;
}

std::string CertificateSubject(const std::string& certificate_path) {
  std::string bytes, why;
  if (!ReadAll(certificate_path, &bytes, &why)) return "";
  BioPtr bio = MemoryBio(bytes);
  X509Ptr cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) return "";
  BioPtr out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert.get()), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<size_t>(std::max(0L, n)));
}

std::string CheckIdentityFiles(const dds::SecurityFiles& f, std::time_t now) {
  X509Ptr identity_ca, cert, permissions_ca;
  if (auto e = LoadCertificate("identity CA", f.identity_ca, now, &identity_ca); !e.empty()) {
    return e;
  }
  if (auto e = LoadCertificate("identity certificate", f.identity_certificate, now, &cert);
      !e.empty()) {
    return e;
  }
  if (auto e = VerifyChain(cert.get(), identity_ca.get(), now); !e.empty()) {
    return "identity certificate " + f.identity_certificate + " is not signed by the identity CA " +
           f.identity_ca + " (" + e + ")";
  }
  std::string key_bytes, why;
  if (!ReadAll(f.private_key, &key_bytes, &why)) {
    return "private key " + f.private_key + ": cannot read (" + why + ")";
  }
  if (key_bytes.find("ENCRYPTED") != std::string::npos) {
    return "private key " + f.private_key + " is encrypted (a password is not supported)";
  }
  BioPtr key_bio = MemoryBio(key_bytes);
  KeyPtr key(PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr));
  if (!key) return "private key " + f.private_key + ": not a PEM key (" + OpenSslError() + ")";
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    return "private key " + f.private_key + " is not the key of " + f.identity_certificate;
  }
  if (auto e = LoadCertificate("permissions CA", f.permissions_ca, now, &permissions_ca);
      !e.empty()) {
    return e;
  }
  VerifiedContent("governance", f.governance, permissions_ca.get(), f.permissions_ca, now, &why);
  if (!why.empty()) return why;
  const std::string permissions = VerifiedContent(
      "permissions", f.permissions, permissions_ca.get(), f.permissions_ca, now, &why);
  if (!why.empty()) return why;
  return CheckGrant(f.permissions, permissions, CertificateSubject(f.identity_certificate), now);
}

std::string PlatformPartition(uint32_t platform_id) {
  std::string name = "stewart/platform/";  // (not literal + string: g++ 12's LTO misreads that)
  name += std::to_string(platform_id);
  return name;
}

dds::ParticipantOptions PlatformsParticipantOptions(const std::vector<uint32_t>& platform_ids) {
  dds::ParticipantOptions o;
  for (const uint32_t id : platform_ids) o.partitions.push_back(PlatformPartition(id));
  return o;
}

namespace {
bool SiteWide(const std::string& role) { return role == "recorder" || role == "viewer"; }
}  // namespace

std::string DefaultIdentity(const std::string& role, uint32_t platform_id) {
  return SiteWide(role) ? role : role + "-" + std::to_string(platform_id);
}

dds::ParticipantOptions ServiceParticipantOptions(const StewartConfig& config,
                                                  const std::string& role) {
  dds::ParticipantOptions o;
  o.partitions = {SiteWide(role) ? std::string(kAllPlatformsPartition)
                                 : PlatformPartition(config.service.platform_id)};
  o.user_data = "stewart " + role;
  if (!config.security.enabled) return o;
  Secure(&o, config.security.dir,
         config.security.identity.empty() ? DefaultIdentity(role, config.service.platform_id)
                                          : config.security.identity,
         config.security.plugin_dir);
  return o;
}

void Secure(dds::ParticipantOptions* o, const std::string& dir, const std::string& identity,
            const std::string& plugin_dir) {
  if (!IsIdentityName(identity)) {
    throw std::runtime_error("'" + identity + "' is not an identity name");
  }
  dds::SecurityFiles files = IdentityFiles(dir, identity);
  files.plugin_dir = plugin_dir;
  if (const std::string e =
          CheckIdentityFiles(files, static_cast<std::time_t>(WallClockNs() / 1000000000));
      !e.empty()) {
    throw std::runtime_error("security identity '" + identity + "': " + e);
  }
  const std::string plugins = plugin_dir.empty() ? dds::DefaultSecurityPluginDir() : plugin_dir;
  for (const char* lib : {"auth", "ac", "crypto"}) {
    const std::string path = plugins + "/libdds_security_" + lib + ".so";
    if (access(path.c_str(), R_OK) != 0) {
      throw std::runtime_error("security plugin " + path + ": cannot read (" +
                               std::strerror(errno) + "): security.plugin_dir");
    }
  }
  o->user_data +=
      " identity=" + identity + " subject=" + CertificateSubject(files.identity_certificate);
  o->security = std::move(files);
}

}  // namespace stewart::security
