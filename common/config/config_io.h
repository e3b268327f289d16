#pragma once
// The one YAML loader for every configuration struct (STYLE.md §3). Sources are applied in
// order: embedded defaults, then each --config file, then each --set key.path=value.
// Any bad input throws ConfigError naming the key, the value given and what is allowed.

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "config/fields.h"

namespace navrl::config {

// Bad configuration input. Processes exit with code 2 on it (common/cli/app.cpp).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Applies a YAML mapping (text) to the fields. `origin` names the source in errors.
void apply_yaml_text(std::string_view yaml, std::string_view origin, const Fields& fields);
void apply_yaml_file(const std::string& path, const Fields& fields);
// Applies one "a.b.c=value" override; value is read as a YAML scalar.
void apply_override(std::string_view assignment, const Fields& fields);
// The fields as a nested YAML document, each value followed by its doc string.
std::string to_yaml(const Fields& fields);

}  // namespace navrl::config
