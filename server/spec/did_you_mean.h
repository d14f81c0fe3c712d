// The "allowed" text of an unknown key in a job spec or a sweep request: the keys the object
// takes, led by the nearest of them when the key looks like a typo of it ("did you mean").
#pragma once

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace sandpile {

// Edit distance with adjacent transpositions (optimal string alignment), case-insensitive:
// "intervall", "intreval" and "Interval" are all near "interval".
inline std::size_t keyDistance(std::string_view a, std::string_view b) {
  const auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

// The nearest candidate within a third of its length (at least 1, at most 3 edits), else "".
// Keys longer than 64 characters are no typo of a field name and are not compared.
inline std::string nearestKey(std::string_view key, const std::vector<std::string_view>& candidates) {
  if (key.size() > 64) return "";
  std::string best;
  std::size_t bestDistance = 0;
  for (std::string_view c : candidates) {
    const std::size_t limit = std::clamp<std::size_t>(c.size() / 3, 1, 3);
    const std::size_t distance = keyDistance(key, c);
    if (distance <= limit && (best.empty() || distance < bestDistance)) {
      best = std::string(c);
      bestDistance = distance;
    }
  }
  return best;
}

// "unknown field; did you mean \"interval\"? allowed keys: interval, height, position" (the
// question only when a key is near).
inline std::string unknownKeyAllowed(std::string_view key, const std::vector<std::string_view>& candidates) {
  std::string text = "unknown field;";
  const std::string near = nearestKey(key, candidates);
  if (!near.empty()) text += " did you mean \"" + near + "\"?";
  text += " allowed keys:";
  for (std::size_t i = 0; i < candidates.size(); ++i) text += (i == 0 ? " " : ", ") + std::string(candidates[i]);
  return text;
}

}  // namespace sandpile
