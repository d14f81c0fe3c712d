// Numbers in messages: the shortest text that reads back as the same double ("0.1",
// "1e-300", "-1", "nan", "inf"), so an error names exactly the value it was given.
#pragma once

#include <charconv>
#include <string>

namespace sandpile {

inline std::string numberText(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

}  // namespace sandpile
