#include "config/fields.h"

#include <sstream>

namespace navrl::config {

void Fields::push(std::string_view name, FieldType type, void* target, Limits limits,
                  std::string_view doc) {
  fields_.push_back(
      Field{prefix_ + std::string(name), type, target, std::move(limits), std::string(doc)});
}

void Fields::add(std::string_view name, bool& v, std::string_view doc) {
  push(name, FieldType::kBool, &v, any(), doc);
}
void Fields::add(std::string_view name, int& v, Limits limits, std::string_view doc) {
  push(name, FieldType::kInt, &v, std::move(limits), doc);
}
void Fields::add(std::string_view name, std::int64_t& v, Limits limits, std::string_view doc) {
  push(name, FieldType::kInt64, &v, std::move(limits), doc);
}
void Fields::add(std::string_view name, double& v, Limits limits, std::string_view doc) {
  push(name, FieldType::kDouble, &v, std::move(limits), doc);
}
void Fields::add(std::string_view name, std::string& v, Limits limits, std::string_view doc) {
  push(name, FieldType::kString, &v, std::move(limits), doc);
}

const Field* Fields::find(std::string_view path) const {
  for (const Field& f : fields_) {
    if (f.path == path) return &f;
  }
  return nullptr;
}

namespace {
std::string number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string bounds(const Limits& l) {
  if (l.min && l.max) return " in [" + number(*l.min) + ", " + number(*l.max) + "]";
  if (l.min) return " >= " + number(*l.min);
  if (l.max) return " <= " + number(*l.max);
  return "";
}
}  // namespace

std::string describe_allowed(const Field& f) {
  switch (f.type) {
    case FieldType::kBool:
      return "a boolean (true or false)";
    case FieldType::kInt:
    case FieldType::kInt64:
      return "an integer" + bounds(f.limits);
    case FieldType::kDouble:
      return "a number" + bounds(f.limits);
    case FieldType::kString: {
      if (f.limits.choices.empty()) return "a string";
      std::string s = "one of ";
      for (std::size_t i = 0; i < f.limits.choices.size(); ++i) {
        s += (i ? ", " : "") + f.limits.choices[i];
      }
      if (f.limits.allow_other_if_path) s += ", or a file path";
      return s;
    }
  }
  return "?";
}

}  // namespace navrl::config
