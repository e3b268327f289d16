#pragma once
// A flat JSON object of numbers, in insertion order: what the benchmarks' --json writes so
// scripts and CI can read one value per key.

#include <string>
#include <utility>
#include <vector>

namespace navrl {

class FlatJson {
 public:
  void add(const std::string& key, double value) { entries_.emplace_back(key, value); }
  std::string text() const;
  // Writes text() to `path`, creating parent directories; throws std::runtime_error.
  void write(const std::string& path) const;

 private:
  std::vector<std::pair<std::string, double>> entries_;
};

}  // namespace navrl
