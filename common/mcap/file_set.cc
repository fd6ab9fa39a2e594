#include "common/mcap/file_set.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <tuple>

namespace stewart::mcap {
namespace {

namespace fs = std::filesystem;

constexpr const char* kExtension = ".mcap";

// The index suffix of a set's file: "-" and 4 to 6 digits before ".mcap" (a longer number, such
// as a run id of seconds since the epoch, is part of the name).
constexpr std::size_t kMinDigits = 4, kMaxDigits = 6;

std::string WithoutExtension(const std::string& name) {
  if (name.size() > 5 && name.compare(name.size() - 5, 5, kExtension) == 0) {
    return name.substr(0, name.size() - 5);
  }
  return name;
}

// "-0012" -> 12; -1 when `suffix` is not an index suffix.
int IndexOf(const std::string& suffix) {
  if (suffix.size() < 1 + kMinDigits || suffix.size() > 1 + kMaxDigits || suffix[0] != '-') {
    return -1;
  }
  int index = 0;
  for (std::size_t i = 1; i < suffix.size(); ++i) {
    if (suffix[i] < '0' || suffix[i] > '9') return -1;
    index = index * 10 + (suffix[i] - '0');
  }
  return index;
}

// A file name as (stem, index): "run.mcap" -> ("run", 0), "run-0012.mcap" -> ("run", 12).
std::pair<std::string, int> StemAndIndex(const std::string& name) {
  const std::string stem = WithoutExtension(name);
  const auto dash = stem.rfind('-');
  if (dash != std::string::npos) {
    const int index = IndexOf(stem.substr(dash));
    if (index >= 0) return {stem.substr(0, dash), index};
  }
  return {stem, 0};
}

}  // namespace

std::string FileSetStem(const std::string& path) {
  return StemAndIndex(fs::path(path).filename().string()).first;
}

std::string FileSetPath(const std::string& base, int index) {
  if (index == 0) return base;
  const std::string stem = WithoutExtension(base);
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "-%04d", index);
  return stem + suffix + kExtension;
}

std::vector<int> FileSetIndices(const std::string& base) {
  const fs::path p(base);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string name = p.filename().string();
  const std::string stem = WithoutExtension(name);  // literally: base's own name
  std::vector<int> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n == name) {
      found.push_back(0);
    } else if (n.size() > stem.size() + 5 && n.compare(0, stem.size(), stem) == 0 &&
               n.compare(n.size() - 5, 5, kExtension) == 0) {
      const int index = IndexOf(n.substr(stem.size(), n.size() - 5 - stem.size()));
      if (index > 0) found.push_back(index);
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

int NextFileIndex(const std::string& base) {
  const std::vector<int> found = FileSetIndices(base);
  return found.empty() ? 0 : found.back() + 1;
}

std::vector<std::string> ExpandFileSet(const std::vector<std::string>& paths) {
  std::vector<std::tuple<std::string, std::string, int, std::string>> files;  // dir, stem, i, path
  auto add = [&](const fs::path& f) {
    const auto [stem, index] = StemAndIndex(f.filename().string());
    files.emplace_back(f.parent_path().string(), stem, index, f.string());
  };
  for (const auto& path : paths) {
    std::error_code ec;
    const auto status = fs::status(path, ec);
    if (ec || !fs::exists(status)) {
      throw std::runtime_error(path + ": cannot open: no such file or directory");
    }
    if (!fs::is_directory(status)) {
      add(path);
      continue;
    }
    size_t found = 0;
    for (const auto& e : fs::directory_iterator(path, ec)) {
      const std::string name = e.path().filename().string();
      if (name.size() > 5 && name.compare(name.size() - 5, 5, kExtension) == 0 &&
          e.is_regular_file(ec)) {
        add(e.path());
        ++found;
      }
    }
    if (ec) throw std::runtime_error(path + ": " + ec.message());
    if (found == 0) throw std::runtime_error(path + ": no .mcap files in this directory");
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  std::vector<std::string> out;
  for (const auto& f : files) out.push_back(std::get<3>(f));
  return out;
}

}  // namespace stewart::mcap
