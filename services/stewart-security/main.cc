// stewart-security: the site's DDS Security documents from its permissions table
// (deploy/security/permissions.toml), and the check a service runs on an identity's files.
// deploy/security/make-pki.sh calls it; openssl does the keys, certificates and signatures.
//
//   stewart-security table --table T          shell-readable lines: "site ORG DAYS PROTECTION",
//                                              then "identity NAME ROLE" per identity
//   stewart-security governance --table T [--protection sign|encrypt]    governance XML
//   stewart-security permissions --table T --identity NAME --not-before ISO --not-after ISO
//                    [--subject DN]            that identity's permissions XML, for the
//                                              certificate of subject DN (RFC 2253)
//   stewart-security check --dir D --identity NAME    0 when its files are good, else 2 and
//                                              the reason naming the file
// Errors in the table name file:line; every error exits 2.

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <ctime>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>
#include <CLI/CLI.hpp>

#include "common/config/stewart_config.h"
#include "common/security/identity.h"

namespace {

struct Role {
  std::string name;
  bool site = false;  // every platform (recorder, viewer)
  std::vector<std::string> publish, subscribe;
};

struct Identity {
  std::string name, role;
  std::vector<uint32_t> platforms;
};

struct Table {
  std::string organisation = "StewartSite";
  int64_t domain_min = 0, domain_max = 230;
  int64_t days = 365;
  std::string protection = "encrypt";
  std::map<std::string, Role> roles;
  std::vector<Identity> identities;
};

class TableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void Fail(const std::string& file, const toml::node* n, const std::string& what) {
  std::ostringstream os;
  os << file;
  if (n != nullptr) os << ':' << n->source().begin.line;
  os << ": " << what;
  throw TableError(os.str());
}

bool IsOrganisation(const std::string& s) {
  return !s.empty() && s.size() <= 64 && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_';
  });
}

// A topic name or pattern of the site: stewart_ then letters, digits, '_' and '*'.
bool IsTopicPattern(const std::string& s) {
  return s.rfind("stewart_", 0) == 0 && s.size() <= 96 &&
         std::all_of(s.begin(), s.end(), [](char c) {
           return std::islower(static_cast<unsigned char>(c)) ||
                  std::isdigit(static_cast<unsigned char>(c)) || c == '_' || c == '*';
         });
}

void RejectUnknown(const std::string& file, const toml::table& t, std::set<std::string> known,
                   const std::string& where) {
  for (const auto& [k, v] : t) {
    if (!known.count(std::string(k.str()))) {
      Fail(file, &v, "unknown key '" + std::string(k.str()) + "' in " + where);
    }
  }
}

std::vector<std::string> Topics(const std::string& file, const toml::table& t,
                                const std::string& key, const std::string& where) {
  const toml::node* n = t.get(key);
  if (n == nullptr) Fail(file, &t, where + " needs " + key + " (a list of topics, may be empty)");
  const toml::array* a = n->as_array();
  if (a == nullptr) Fail(file, n, where + "." + key + " must be a list of topic names");
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    const auto s = e.value<std::string>();
    if (!s || !IsTopicPattern(*s)) {
      Fail(file, &e,
           where + "." + key + ": '" + (s ? *s : std::string("?")) +
               "' is not a stewart_ topic name or pattern");
    }
    out.push_back(*s);
  }
  return out;
}

Table LoadTable(const std::string& file) {
  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << file << ':' << e.source().begin.line << ": " << e.description();
    throw TableError(os.str());
  }
  RejectUnknown(file, root, {"site", "roles", "identity"}, "the table");
  Table t;
  if (const toml::table* site = root["site"].as_table()) {
    RejectUnknown(file, *site, {"organisation", "domains", "days", "protection"}, "[site]");
    if (const toml::node* n = site->get("organisation")) {
      const auto v = n->value<std::string>();
      if (!v || !IsOrganisation(*v)) {
        Fail(file, n, "site.organisation must be 1-64 letters, digits, '.', '-', '_'");
      }
      t.organisation = *v;
    }
    if (const toml::node* n = site->get("domains")) {
      const toml::array* a = n->as_array();
      const auto lo = a != nullptr && a->size() == 2 ? (*a)[0].value<int64_t>() : std::nullopt;
      const auto hi = a != nullptr && a->size() == 2 ? (*a)[1].value<int64_t>() : std::nullopt;
      if (!lo || !hi || *lo < 0 || *hi > 230 || *lo > *hi) {
        Fail(file, n, "site.domains must be [min, max] with 0 <= min <= max <= 230");
      }
      t.domain_min = *lo;
      t.domain_max = *hi;
    }
    if (const toml::node* n = site->get("days")) {
      const auto v = n->value<int64_t>();
      if (!n->is_integer() || !v || *v < 1 || *v > 3650) {
        Fail(file, n, "site.days must be an integer in [1, 3650]");
      }
      t.days = *v;
    }
    if (const toml::node* n = site->get("protection")) {
      const auto v = n->value<std::string>();
      if (!v || (*v != "sign" && *v != "encrypt")) {
        Fail(file, n, "site.protection must be \"sign\" or \"encrypt\"");
      }
      t.protection = *v;
    }
  }
  const toml::table* roles = root["roles"].as_table();
  if (roles == nullptr) Fail(file, nullptr, "no [roles.*] tables");
  for (const auto& [k, v] : *roles) {
    const toml::table* r = v.as_table();
    const std::string name(k.str());
    if (r == nullptr) Fail(file, &v, "roles." + name + " must be a table");
    if (!stewart::IsIdentityName(name)) Fail(file, &v, "role name '" + name + "' is not a name");
    RejectUnknown(file, *r, {"site", "publish", "subscribe"}, "[roles." + name + "]");
    Role role;
    role.name = name;
    if (const toml::node* s = r->get("site")) {
      if (!s->is_boolean()) Fail(file, s, "roles." + name + ".site must be true or false");
      role.site = *s->value<bool>();
    }
    role.publish = Topics(file, *r, "publish", "roles." + name);
    role.subscribe = Topics(file, *r, "subscribe", "roles." + name);
    t.roles[name] = role;
  }
  const toml::array* ids = root["identity"].as_array();
  if (ids == nullptr || ids->empty()) Fail(file, nullptr, "no [[identity]] entries");
  std::set<std::string> names;
  for (const toml::node& n : *ids) {
    const toml::table* e = n.as_table();
    if (e == nullptr) Fail(file, &n, "[[identity]] must be a table");
    RejectUnknown(file, *e, {"name", "role", "platforms"}, "[[identity]]");
    Identity id;
    const auto name = (*e)["name"].value<std::string>();
    if (!name || !stewart::IsIdentityName(*name)) {
      Fail(file, &n, "identity.name must be 1-64 letters, digits, '-', '_'");
    }
    if (!names.insert(*name).second) Fail(file, &n, "identity '" + *name + "' appears twice");
    id.name = *name;
    const auto role = (*e)["role"].value<std::string>();
    if (!role || !t.roles.count(*role)) {
      Fail(file, &n,
           "identity " + id.name + ": role '" + role.value_or("") + "' is not in [roles]");
    }
    id.role = *role;
    const toml::node* p = e->get("platforms");
    const bool site = t.roles[id.role].site;
    if (site && p != nullptr) {
      Fail(file, p, "identity " + id.name + ": a site role (" + id.role + ") has no platforms");
    }
    if (!site) {
      const toml::array* a = p != nullptr ? p->as_array() : nullptr;
      if (a == nullptr || a->empty()) {
        Fail(file, p != nullptr ? p : &n,
             "identity " + id.name + " needs platforms = [ids] (role " + id.role + ")");
      }
      for (const toml::node& x : *a) {
        const auto v = x.value<int64_t>();
        if (!x.is_integer() || !v || *v < 0 || *v > 0xffffffffLL) {
          Fail(file, &x, "identity " + id.name + ": a platform id is an integer in [0, 2^32)");
        }
        id.platforms.push_back(static_cast<uint32_t>(*v));
      }
    }
    t.identities.push_back(id);
  }
  return t;
}

std::string Domains(const Table& t) {
  std::ostringstream os;
  os << "<domains><id_range><min>" << t.domain_min << "</min><max>" << t.domain_max
     << "</max></id_range></domains>";
  return os.str();
}

const char* kHeader =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
    "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/";

std::string Governance(const Table& t, const std::string& protection) {
  const std::string data = protection == "encrypt" ? "ENCRYPT" : "SIGN";
  std::ostringstream os;
  os << kHeader << "omg_shared_ca_governance.xsd\">\n"
     << "  <domain_access_rules>\n    <domain_rule>\n      " << Domains(t) << "\n"
     << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
     << "      <enable_join_access_control>true</enable_join_access_control>\n"
     << "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
     << "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
     << "      <rtps_protection_kind>SIGN</rtps_protection_kind>\n"
     << "      <topic_access_rules>\n        <topic_rule>\n"
     << "          <topic_expression>*</topic_expression>\n"
     << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
     << "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
     << "          <enable_read_access_control>true</enable_read_access_control>\n"
     << "          <enable_write_access_control>true</enable_write_access_control>\n"
     << "          <metadata_protection_kind>SIGN</metadata_protection_kind>\n"
     << "          <data_protection_kind>" << data << "</data_protection_kind>\n"
     << "        </topic_rule>\n      </topic_access_rules>\n"
     << "    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return os.str();
}

std::string Criteria(const char* tag, const std::vector<std::string>& topics,
                     const std::vector<std::string>& partitions) {
  std::ostringstream os;
  os << "        <" << tag << ">\n          <topics>";
  for (const auto& x : topics) os << "<topic>" << x << "</topic>";
  os << "</topics>\n          <partitions>";
  for (const auto& p : partitions) os << "<partition>" << p << "</partition>";
  os << "</partitions>\n        </" << tag << ">\n";
  return os.str();
}

std::string Permissions(const Table& t, const Identity& id, const std::string& subject,
                        const std::string& not_before, const std::string& not_after) {
  const Role& role = t.roles.at(id.role);
  std::vector<std::string> partitions;
  if (role.site) {
    partitions.push_back(stewart::security::kAllPlatformsPartition);
  } else {
    for (const uint32_t p : id.platforms) {
      partitions.push_back(stewart::security::PlatformPartition(p));
    }
  }
  std::ostringstream os;
  os << kHeader << "omg_shared_ca_permissions.xsd\">\n  <permissions>\n"
     << "    <grant name=\"" << id.name << "\">\n"
     << "      <subject_name>" << subject << "</subject_name>\n"
     << "      <validity><not_before>" << not_before << "</not_before><not_after>" << not_after
     << "</not_after></validity>\n"
     << "      <allow_rule>\n        " << Domains(t) << "\n";
  if (!role.publish.empty()) os << Criteria("publish", role.publish, partitions);
  if (!role.subscribe.empty()) os << Criteria("subscribe", role.subscribe, partitions);
  os << "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n"
     << "  </permissions>\n</dds>\n";
  return os.str();
}

bool IsIsoTime(const std::string& s) {
  int y, mo, d, h, mi, se;
  char z = 0;
  return s.size() == 20 &&
         std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%c", &y, &mo, &d, &h, &mi, &se, &z) == 7 &&
         z == 'Z';
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stewart-security: DDS Security documents of a stewart site, and identity checks"};
  app.require_subcommand(1);
  std::string table, protection, identity, not_before, not_after, dir, subject;
  CLI::App* tab = app.add_subcommand("table", "the table as shell-readable lines");
  tab->add_option("--table", table, "permissions table (TOML)")->required();
  CLI::App* gov = app.add_subcommand("governance", "the governance document (XML)");
  gov->add_option("--table", table, "permissions table (TOML)")->required();
  gov->add_option("--protection", protection, "override site.protection")
      ->check(CLI::IsMember({"sign", "encrypt"}));
  CLI::App* perm = app.add_subcommand("permissions", "one identity's permissions (XML)");
  perm->add_option("--table", table, "permissions table (TOML)")->required();
  perm->add_option("--identity", identity, "identity name")->required();
  perm->add_option("--not-before", not_before, "grant valid from (YYYY-MM-DDTHH:MM:SSZ)")
      ->required();
  perm->add_option("--not-after", not_after, "grant valid until (YYYY-MM-DDTHH:MM:SSZ)")
      ->required();
  perm->add_option("--subject", subject,
                   "the certificate's subject, RFC 2253 (default CN=NAME,O=ORGANISATION)");
  CLI::App* check = app.add_subcommand("check", "check one identity's files in a site PKI");
  check->add_option("--dir", dir, "the site PKI directory")->required();
  check->add_option("--identity", identity, "identity name")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    if (check->parsed()) {
      if (!stewart::IsIdentityName(identity)) {
        std::cerr << "stewart-security: '" << identity << "' is not an identity name\n";
        return 2;
      }
      const auto files = stewart::security::IdentityFiles(dir, identity);
      const std::string e = stewart::security::CheckIdentityFiles(files, std::time(nullptr));
      if (!e.empty()) {
        std::cerr << "stewart-security: identity '" << identity << "': " << e << "\n";
        return 2;
      }
      std::cout << "identity " << identity << ": "
                << stewart::security::CertificateSubject(files.identity_certificate) << ", ok\n";
      return 0;
    }
    const Table t = LoadTable(table);
    if (tab->parsed()) {
      std::cout << "site " << t.organisation << ' ' << t.days << ' ' << t.protection << '\n';
      for (const Identity& id : t.identities) {
        std::cout << "identity " << id.name << ' ' << id.role << '\n';
      }
    } else if (gov->parsed()) {
      std::cout << Governance(t, protection.empty() ? t.protection : protection);
    } else if (perm->parsed()) {
      if (!IsIsoTime(not_before) || !IsIsoTime(not_after)) {
        std::cerr << "stewart-security: --not-before/--not-after must be YYYY-MM-DDTHH:MM:SSZ\n";
        return 2;
      }
      const auto it = std::find_if(t.identities.begin(), t.identities.end(),
                                   [&](const Identity& i) { return i.name == identity; });
      if (it == t.identities.end()) {
        std::cerr << "stewart-security: " << table << ": no identity '" << identity << "'\n";
        return 2;
      }
      const std::string dn = subject.empty() ? "CN=" + it->name + ",O=" + t.organisation : subject;
      bool ours = false;  // one of its components is CN=NAME
      std::stringstream parts(dn);
      for (std::string part; std::getline(parts, part, ',');) ours |= part == "CN=" + it->name;
      if (!ours || dn.find_first_of("<>&\"") != std::string::npos) {
        std::cerr << "stewart-security: --subject '" << dn << "' is not identity " << it->name
                  << "'s (CN=" << it->name << ")\n";
        return 2;
      }
      std::cout << Permissions(t, *it, dn, not_before, not_after);
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "stewart-security: " << e.what() << "\n";
    return 2;
  }
}
