#pragma once
// A tiny reflection layer for configuration structs (STYLE.md §3): every config struct lists
// its members once in `describe(Fields&)`, with limits and a doc string; the one YAML loader
// (config_io.cpp) reads, validates, overrides and prints any struct tree through that list.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace navrl::config {

// What values a field accepts. Numeric fields use [min, max]; string fields may list choices.
struct Limits {
  std::optional<double> min;
  std::optional<double> max;
  std::vector<std::string> choices;  // empty: any string
  bool allow_other_if_path = false;  // strings: a choice, or anything containing '/' or '.'
};

inline Limits range(double lo, double hi) { return Limits{lo, hi, {}, false}; }
inline Limits at_least(double lo) { return Limits{lo, std::nullopt, {}, false}; }
inline Limits one_of(std::vector<std::string> choices) {
  return Limits{std::nullopt, std::nullopt, std::move(choices), false};
}
inline Limits one_of_or_path(std::vector<std::string> choices) {
  return Limits{std::nullopt, std::nullopt, std::move(choices), true};
}
inline Limits any() { return Limits{}; }

enum class FieldType { kBool, kInt, kInt64, kDouble, kString };

struct Field {
  std::string path;  // dotted, e.g. "dds.domain_id"
  FieldType type;
  void* target;  // points into the struct being described
  Limits limits;
  std::string doc;
};

// Collects the fields of one struct tree, with dotted paths.
class Fields {
 public:
  void add(std::string_view name, bool& v, std::string_view doc);
  void add(std::string_view name, int& v, Limits limits, std::string_view doc);
  void add(std::string_view name, std::int64_t& v, Limits limits, std::string_view doc);
  void add(std::string_view name, double& v, Limits limits, std::string_view doc);
  void add(std::string_view name, std::string& v, Limits limits, std::string_view doc);

  // Describes a nested struct under `name.` (the struct has `void describe(Fields&)`).
  template <class Section>
  void section(std::string_view name, Section& s) {
    const std::size_t saved = prefix_.size();
    prefix_.append(name).append(".");
    s.describe(*this);
    prefix_.resize(saved);
  }

  const std::vector<Field>& list() const { return fields_; }
  const Field* find(std::string_view path) const;

 private:
  void push(std::string_view name, FieldType type, void* target, Limits limits,
            std::string_view doc);
  std::string prefix_;
  std::vector<Field> fields_;
};

// Describes what a field accepts, e.g. "an integer in [0, 232]" (used in error messages).
std::string describe_allowed(const Field& f);

}  // namespace navrl::config
