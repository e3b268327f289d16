#include "util/flat_json.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace navrl {

std::string FlatJson::text() const {
  std::ostringstream js;
  js << "{";
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    js << (i ? ",\n  " : "\n  ") << '"' << entries_[i].first << "\": ";
    // JSON has no NaN or infinity: a value that could not be measured is null.
    if (std::isfinite(entries_[i].second)) {
      js << std::setprecision(10) << entries_[i].second;  // counts up to 1e10 exactly
    } else {
      js << "null";
    }
  }
  js << "\n}\n";
  return js.str();
}

void FlatJson::write(const std::string& path) const {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p);
  out << text();
  if (!out) throw std::runtime_error("cannot write JSON to '" + path + "'");
}

}  // namespace navrl
