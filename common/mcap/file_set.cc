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

// A file name as (stem, index): "run.mcap" -> ("run", 0), "run-0012.mcap" -> ("run", 12).
std::pair<std::string, int> StemAndIndex(const std::string& name) {
  std::string stem = name;
  if (stem.size() > 5 && stem.compare(stem.size() - 5, 5, kExtension) == 0) {
    stem.resize(stem.size() - 5);
  }
  const auto dash = stem.rfind('-');
  if (dash != std::string::npos && stem.size() - dash - 1 >= 4 &&
      stem.find_first_not_of("0123456789", dash + 1) == std::string::npos) {
    return {stem.substr(0, dash), std::stoi(stem.substr(dash + 1))};
  }
  return {stem, 0};
}

}  // namespace

std::string FileSetPath(const std::string& base, int index) {
  if (index == 0) return base;
  std::string stem = base;
  if (stem.size() > 5 && stem.compare(stem.size() - 5, 5, kExtension) == 0) {
    stem.resize(stem.size() - 5);
  }
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "-%04d", index);
  return stem + suffix + kExtension;
}

int NextFileIndex(const std::string& base) {
  const fs::path p(base);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const auto [stem, unused] = StemAndIndex(p.filename().string());
  int next = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= 5 || name.compare(name.size() - 5, 5, kExtension) != 0) continue;
    const auto [s, index] = StemAndIndex(name);
    if (s != stem) continue;
    // base itself is index 0; an indexed name only counts when it is base's sibling.
    if (index == 0 && name != p.filename().string()) continue;
    next = std::max(next, index + 1);
  }
  return next;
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
    if (ec || !fs::exists(status)) throw std::runtime_error(path + ": no such file or directory");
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
