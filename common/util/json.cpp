#include "util/json.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace navrl {

std::string json_quote(const std::string& s) {
  std::string q = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        q += "\\\"";
        break;
      case '\\':
        q += "\\\\";
        break;
      case '\n':
        q += "\\n";
        break;
      case '\t':
        q += "\\t";
        break;
      case '\r':
        q += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          q += buf;
        } else {
          q += c;
        }
    }
  }
  return q + "\"";
}

JsonObject& JsonObject::add(const std::string& key, double value) {
  std::ostringstream os;
  if (std::isfinite(value)) {
    os.precision(10);
    os << value;
  } else {
    os << "null";
  }
  entries_.emplace_back(key, Literal{os.str()});
  return *this;
}

JsonObject& JsonObject::add(const std::string& key, bool value) {
  entries_.emplace_back(key, Literal{value ? "true" : "false"});
  return *this;
}

JsonObject& JsonObject::add(const std::string& key, const std::string& value) {
  entries_.emplace_back(key, Literal{json_quote(value)});
  return *this;
}

JsonObject& JsonObject::add(const std::string& key, JsonObject value) {
  entries_.emplace_back(key, std::make_shared<const JsonObject>(std::move(value)));
  return *this;
}

JsonObject& JsonObject::add(const std::string& key, std::vector<JsonObject> array) {
  entries_.emplace_back(key, std::make_shared<const std::vector<JsonObject>>(std::move(array)));
  return *this;
}

void JsonObject::write_to(std::string& out, int indent) const {
  if (entries_.empty()) {
    out += "{}";
    return;
  }
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  out += "{";
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    out += i ? ",\n" : "\n";
    out += pad + json_quote(entries_[i].first) + ": ";
    const Value& v = entries_[i].second;
    if (const auto* lit = std::get_if<Literal>(&v)) {
      out += lit->text;
    } else if (const auto* obj = std::get_if<std::shared_ptr<const JsonObject>>(&v)) {
      (*obj)->write_to(out, indent + 2);
    } else {
      const auto& items = *std::get<std::shared_ptr<const std::vector<JsonObject>>>(v);
      out += "[";
      for (std::size_t k = 0; k < items.size(); ++k) {
        out += (k ? ",\n" : "\n") + pad + "  ";
        items[k].write_to(out, indent + 4);
      }
      out += items.empty() ? "]" : "\n" + pad + "]";
    }
  }
  out += "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "}";
}

std::string JsonObject::text() const {
  std::string out;
  write_to(out, 0);
  return out + "\n";
}

void JsonObject::write(const std::string& path) const {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p);
  out << text();
  if (!out) throw std::runtime_error("cannot write JSON to '" + path + "'");
}

std::optional<double> read_json_number(const std::string& path,
                                       const std::vector<std::string>& keys) {
  // JSON is YAML (1.2 flow style): the configuration's parser reads it.
  try {
    YAML::Node n = YAML::LoadFile(path);
    for (const std::string& k : keys) {
      if (!n.IsMap() || !n[k]) return std::nullopt;
      n = n[k];
    }
    if (!n.IsScalar() || n.Scalar() == "null") return std::nullopt;
    return n.as<double>();
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

}  // namespace navrl
