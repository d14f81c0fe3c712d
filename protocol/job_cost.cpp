#include "job_cost.h"

namespace sandpile {

double resultSeconds(const nlohmann::json& results, int& estimated, int& unknown) {
  const auto number = [&](const char* key) {
    const auto it = results.find(key);
    return it != results.end() && it->is_number() ? it->get<double>() : 0.0;
  };
  const double wall = number("wall_seconds");
  const auto resumed = results.find("resumed");
  if (resumed == results.end() || !resumed->is_boolean() || !resumed->get<bool>()) return wall;
  const double steps = number("steps"), from = number("resumed_from_step");
  if (!(from > 0) || !(steps > from)) {
    ++unknown;
    return wall;
  }
  ++estimated;
  return wall + number("run_seconds") * (steps / (steps - from) - 1.0);
}

}  // namespace sandpile
