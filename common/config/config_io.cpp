#include "config/config_io.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace navrl::config {
namespace {

[[noreturn]] void fail(std::string_view origin, const std::string& what) {
  throw ConfigError("config error in " + std::string(origin) + ": " + what);
}

std::string known_keys_under(const Fields& fields, const std::string& section) {
  // Lists the immediate children of `section` ("" = root), e.g. "domain_id, profile, ...".
  std::vector<std::string> keys;
  const std::string prefix = section.empty() ? "" : section + ".";
  for (const Field& f : fields.list()) {
    if (f.path.compare(0, prefix.size(), prefix) != 0) continue;
    std::string rest = f.path.substr(prefix.size());
    rest = rest.substr(0, rest.find('.'));
    if (std::find(keys.begin(), keys.end(), rest) == keys.end()) keys.push_back(rest);
  }
  std::string out;
  for (std::size_t i = 0; i < keys.size(); ++i) out += (i ? ", " : "") + keys[i];
  return out;
}

bool is_section(const Fields& fields, const std::string& path) {
  const std::string prefix = path + ".";
  for (const Field& f : fields.list()) {
    if (f.path.compare(0, prefix.size(), prefix) == 0) return true;
  }
  return false;
}

[[noreturn]] void fail_unknown(const Fields& fields, std::string_view origin,
                               const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string parent = dot == std::string::npos ? "" : path.substr(0, dot);
  fail(origin, "unknown key '" + path + "'; known keys" +
                   (parent.empty() ? "" : " in '" + parent + "'") + ": " +
                   known_keys_under(fields, parent));
}

template <class Int>
bool parse_int(const std::string& s, Int& out) {
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last && first != last;
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  std::size_t used = 0;
  try {
    out = std::stod(s, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == s.size() && std::isfinite(out);
}

void check_range(const Field& f, double v, const std::string& given, std::string_view origin) {
  if ((f.limits.min && v < *f.limits.min) || (f.limits.max && v > *f.limits.max)) {
    fail(origin, "key '" + f.path + "': value '" + given + "' is out of range; expected " +
                     describe_allowed(f));
  }
}

// Sets one field from a YAML scalar's text, validating type and limits.
void assign(const Field& f, const std::string& text, std::string_view origin) {
  auto wrong_type = [&]() {
    fail(origin, "key '" + f.path + "': value '" + text + "' has the wrong type; expected " +
                     describe_allowed(f));
  };
  switch (f.type) {
    case FieldType::kBool: {
      static const std::map<std::string, bool> words = {
          {"true", true}, {"false", false}, {"True", true}, {"False", false}, {"yes", true},
          {"no", false},  {"on", true},     {"off", false}, {"1", true},      {"0", false}};
      auto it = words.find(text);
      if (it == words.end()) wrong_type();
      *static_cast<bool*>(f.target) = it->second;
      return;
    }
    case FieldType::kInt: {
      int v = 0;
      if (!parse_int(text, v)) wrong_type();
      check_range(f, v, text, origin);
      *static_cast<int*>(f.target) = v;
      return;
    }
    case FieldType::kInt64: {
      std::int64_t v = 0;
      if (!parse_int(text, v)) wrong_type();
      check_range(f, static_cast<double>(v), text, origin);
      *static_cast<std::int64_t*>(f.target) = v;
      return;
    }
    case FieldType::kDouble: {
      double v = 0;
      if (!parse_double(text, v)) wrong_type();
      check_range(f, v, text, origin);
      *static_cast<double*>(f.target) = v;
      return;
    }
    case FieldType::kString: {
      const auto& choices = f.limits.choices;
      const bool listed = std::find(choices.begin(), choices.end(), text) != choices.end();
      const bool path_like = text.find_first_of("/.") != std::string::npos;
      if (!choices.empty() && !listed && !(f.limits.allow_other_if_path && path_like)) {
        fail(origin, "key '" + f.path + "': value '" + text + "' is not allowed; expected " +
                         describe_allowed(f));
      }
      *static_cast<std::string*>(f.target) = text;
      return;
    }
  }
}

void apply_node(const YAML::Node& node, const std::string& prefix, const Fields& fields,
                std::string_view origin) {
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    const YAML::Node& value = kv.second;
    const Field* field = fields.find(path);
    if (value.IsMap()) {
      if (!is_section(fields, path)) {
        if (field) {
          fail(origin, "key '" + path + "': got a mapping; expected " + describe_allowed(*field));
        }
        fail_unknown(fields, origin, path);
      }
      apply_node(value, path, fields, origin);
      continue;
    }
    if (!field) {
      if (is_section(fields, path)) {
        fail(origin, "key '" + path + "' is a section; expected a mapping with keys: " +
                         known_keys_under(fields, path));
      }
      fail_unknown(fields, origin, path);
    }
    if (!value.IsScalar()) {
      fail(origin, "key '" + path + "': got " + (value.IsNull() ? "no value" : "a list") +
                       "; expected " + describe_allowed(*field));
    }
    assign(*field, value.Scalar(), origin);
  }
}

std::string format_value(const Field& f) {
  switch (f.type) {
    case FieldType::kBool:
      return *static_cast<const bool*>(f.target) ? "true" : "false";
    case FieldType::kInt:
      return std::to_string(*static_cast<const int*>(f.target));
    case FieldType::kInt64:
      return std::to_string(*static_cast<const std::int64_t*>(f.target));
    case FieldType::kDouble: {
      // Shortest text that reads back to the same double, so defaults round-trip exactly.
      char buf[64];
      auto [end, ec] = std::to_chars(buf, buf + sizeof buf, *static_cast<const double*>(f.target));
      std::string s(buf, end);
      if (s.find_first_of(".en") == std::string::npos) s += ".0";
      return s;
    }
    case FieldType::kString:
      return *static_cast<const std::string*>(f.target);
  }
  return "";
}

}  // namespace

void apply_yaml_text(std::string_view yaml, std::string_view origin, const Fields& fields) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    fail(origin, std::string("not valid YAML: ") + e.what());
  }
  if (root.IsNull()) return;  // an empty file changes nothing
  if (!root.IsMap()) fail(origin, "the top level must be a mapping of sections");
  apply_node(root, "", fields, origin);
}

void apply_yaml_file(const std::string& path, const Fields& fields) {
  std::ifstream in(path);
  if (!in) throw ConfigError("config error: cannot open config file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  apply_yaml_text(text.str(), "'" + path + "'", fields);
}

void apply_override(std::string_view assignment, const Fields& fields) {
  const std::string origin = "--set " + std::string(assignment);
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    fail(origin, "expected key.path=value");
  }
  const std::string path(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));
  const Field* field = fields.find(path);
  if (!field) {
    if (is_section(fields, path)) {
      fail(origin, "key '" + path +
                       "' is a section; set one of its keys: " + known_keys_under(fields, path));
    }
    fail_unknown(fields, origin, path);
  }
  // Read the value as YAML so quoting works the same as in files ("--set run.run_id='a b'").
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail(origin, "value '" + text + "' is not a valid YAML scalar: " + e.what());
  }
  if (text.empty() || value.IsNull()) {
    if (field->type == FieldType::kString && text.empty()) {
      assign(*field, "", origin);
      return;
    }
    fail(origin, "key '" + path + "': no value given; expected " + describe_allowed(*field));
  }
  if (!value.IsScalar()) {
    fail(origin, "key '" + path + "': value '" + text + "' is not a scalar; expected " +
                     describe_allowed(*field));
  }
  assign(*field, value.Scalar(), origin);
}

std::string to_yaml(const Fields& fields) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  std::vector<std::string> open;  // the sections currently open
  for (const Field& f : fields.list()) {
    std::vector<std::string> parts;
    std::stringstream ss(f.path);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) {
      ++common;
    }
    while (open.size() > common) {
      out << YAML::EndMap;
      open.pop_back();
    }
    for (std::size_t i = common; i + 1 < parts.size(); ++i) {
      out << YAML::Key << parts[i] << YAML::Value << YAML::BeginMap;
      open.push_back(parts[i]);
    }
    out << YAML::Key << parts.back() << YAML::Value;
    if (f.type == FieldType::kString) {
      out << YAML::DoubleQuoted << format_value(f);
    } else {
      out << YAML::Flow << format_value(f);
    }
    if (!f.doc.empty()) out << YAML::Comment(f.doc);
  }
  while (!open.empty()) {
    out << YAML::EndMap;
    open.pop_back();
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace navrl::config
