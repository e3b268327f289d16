#pragma once
// navrl's one JSON writer: an object of numbers, strings, booleans, nested objects and
// arrays of objects, in insertion order. Benchmarks (--json), summaries, evaluation results and log
// info use it, so scripts and CI read every file the same way.

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace navrl {

class JsonObject {
 public:
  // Numbers keep 10 significant digits (counts up to 1e10 exactly); NaN and infinities,
  // which JSON lacks, are written as null ("could not be measured").
  JsonObject& add(const std::string& key, double value);
  JsonObject& add(const std::string& key, int value) {
    return add(key, static_cast<double>(value));
  }
  JsonObject& add(const std::string& key, bool value);
  JsonObject& add(const std::string& key, const std::string& value);
  JsonObject& add(const std::string& key, const char* value) {
    return add(key, std::string(value));
  }
  JsonObject& add(const std::string& key, JsonObject value);
  JsonObject& add(const std::string& key, std::vector<JsonObject> array);

  bool empty() const { return entries_.empty(); }
  std::string text() const;  // pretty-printed, two spaces per level, trailing newline
  // Writes text() to `path`, creating parent directories; throws std::runtime_error.
  void write(const std::string& path) const;

 private:
  struct Literal {
    std::string text;  // already JSON: a number, true/false/null or a quoted string
  };
  using Value = std::variant<Literal, std::shared_ptr<const JsonObject>,
                             std::shared_ptr<const std::vector<JsonObject>>>;
  void write_to(std::string& out, int indent) const;
  std::vector<std::pair<std::string, Value>> entries_;
};

// `s` as a JSON string literal, quotes included.
std::string json_quote(const std::string& s);

// The number at keys[0].keys[1]... of the JSON file at `path` (what another navrl process
// wrote with JsonObject); nullopt if the file, a key or a number is missing (null counts
// as missing).
std::optional<double> read_json_number(const std::string& path,
                                       const std::vector<std::string>& keys);

}  // namespace navrl
