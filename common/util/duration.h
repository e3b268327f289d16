#pragma once
// "1h02m05s" style durations for progress lines (ETA, elapsed).
#include <string>

namespace navrl {

std::string format_duration(double seconds);

}  // namespace navrl
