#pragma once

// A service's DDS Security identity on the site PKI (deploy/security/make-pki.sh), and the
// checks a service runs on its files before it joins the domain, so that a missing, expired or
// untrusted file ends it with exit 2 and a message naming the file and the reason (Cyclone's
// own refusal is a bare "create participant failed").
//
// The PKI directory holds:
//   identity_ca.pem, permissions_ca.pem      the two CAs' certificates (never their keys)
//   governance.p7s                           the governance, signed by the permissions CA
//   identities/NAME/cert.pem, key.pem        one identity's certificate (by the identity CA)
//   identities/NAME/permissions.p7s          and its permissions (by the permissions CA)

#include <ctime>
#include <string>
#include <vector>

#include "common/config/stewart_config.h"
#include "common/dds/dds.h"

namespace stewart::security {

// The files of identity `name` in the PKI directory `dir` (no check that they exist).
dds::SecurityFiles IdentityFiles(const std::string& dir, const std::string& name);

// "" when every file is readable and consistent at time `now`: the identity certificate is
// signed by the identity CA and valid, the key is its key, the governance and the permissions
// are S/MIME signed by the permissions CA, and the permissions grant the certificate's subject
// and are valid. Otherwise the first problem found, naming the file (e.g. "identity
// certificate /pki/identities/plant-0/cert.pem expired on 2026-12-14 10:00:00 UTC").
std::string CheckIdentityFiles(const dds::SecurityFiles& files, std::time_t now);

// The certificate's subject as the permissions document names it ("CN=plant-0,O=Site");
// "" when the file is not a PEM certificate.
std::string CertificateSubject(const std::string& certificate_path);

// The partition of platform `platform_id` (every writer and reader of its services), and the
// one a recorder or viewer of every platform reads ("stewart/platform/*").
std::string PlatformPartition(uint32_t platform_id);
inline constexpr const char* kAllPlatformsPartition = "stewart/platform/*";

// An unsecured participant in the partitions of these platforms (a tool or a test acting for
// them: publishing for several, or reading one).
dds::ParticipantOptions PlatformsParticipantOptions(const std::vector<uint32_t>& platform_ids);

// The identity a service of `role` (plant, controller, cueing, host, operator: one platform;
// recorder, viewer: the site) uses when security.identity is empty: "plant-<platform_id>",
// "recorder", ...
std::string DefaultIdentity(const std::string& role, uint32_t platform_id);

// The participant of a service: its platform's partition (every platform's for the recorder
// and viewers), USER_DATA naming the service and its identity, and with security.enabled the
// identity's files, checked first: throws std::runtime_error with CheckIdentityFiles's message.
dds::ParticipantOptions ServiceParticipantOptions(const StewartConfig& config,
                                                  const std::string& role);

// Secures `options` with identity `identity` of the PKI in `dir` (plugins in `plugin_dir`, ""
// for Debian's): checks the name, its files (CheckIdentityFiles) and the plugins, names the
// identity and its subject in the USER_DATA. Throws std::runtime_error with the problem.
void Secure(dds::ParticipantOptions* options, const std::string& dir, const std::string& identity,
            const std::string& plugin_dir);

}  // namespace stewart::security
