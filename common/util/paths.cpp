#include "util/paths.h"

#include <filesystem>
#include <vector>

namespace navrl {

std::string find_project_path(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (p.is_absolute() || fs::exists(p)) return path;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return path;
  std::vector<fs::path> candidates{exe.parent_path() / ".." / ".." / p};
  fs::path rest;  // `path` without its first component (deploy/envs -> envs)
  for (auto it = std::next(p.begin()); it != p.end(); ++it) rest /= *it;
  if (!rest.empty()) candidates.push_back(exe.parent_path() / ".." / "share" / "navrl" / rest);
  for (const fs::path& c : candidates) {
    if (fs::exists(c)) return fs::weakly_canonical(c).string();
  }
  return path;
}

}  // namespace navrl
