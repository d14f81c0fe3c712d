// "Did you mean": an unknown key of a job spec or a sweep request is answered with the keys
// its object takes, led by the nearest one when it looks like a typo of it (did_you_mean.h).
#include "did_you_mean.h"
#include "jobspec.h"

#include <gtest/gtest.h>

#include <string>

namespace sandpile {
namespace {

TEST(DidYouMean, KeyDistanceCountsEditsAndSwapsIgnoringCase) {
  EXPECT_EQ(keyDistance("interval", "interval"), 0u);
  EXPECT_EQ(keyDistance("Interval", "interval"), 0u);
  EXPECT_EQ(keyDistance("intervall", "interval"), 1u);
  EXPECT_EQ(keyDistance("intreval", "interval"), 1u);  // a swap is one edit
  EXPECT_EQ(keyDistance("kn", "k_n"), 1u);
  EXPECT_EQ(keyDistance("", "mu"), 2u);
  EXPECT_EQ(nearestKey("mu_", {"mu", "k_n"}), "mu");
  EXPECT_EQ(nearestKey("xyz", {"mu", "k_n"}), "");
}

TEST(DidYouMean, AJobSpecsUnknownFieldNamesTheNearestKeyOnlyWhenNear) {
  const auto allowedOf = [](const std::string& text, const std::string& path) {
    const SpecResult r = parseJobSpec(text);
    for (const FieldError& e : r.errors)
      if (e.path == path) return e.allowed;
    return std::string("(no error at " + path + ")");
  };
  // A doubled letter, a swap, a case slip: each names the key.
  EXPECT_NE(allowedOf(R"({"scene": {"feed": {"intervall": 5}}})", "scene.feed.intervall").find("did you mean \"interval\"?"),
            std::string::npos);
  EXPECT_NE(allowedOf(R"({"run": {"durtaion": 5}})", "run.durtaion").find("did you mean \"duration\"?"), std::string::npos);
  EXPECT_NE(allowedOf(R"({"Scene": {}})", "Scene").find("did you mean \"scene\"?"), std::string::npos);
  // A word that is no key's typo gets the list alone.
  const std::string far = allowedOf(R"({"run": {"banana": 5}})", "run.banana");
  EXPECT_EQ(far.rfind("unknown field; allowed keys: ", 0), 0u) << far;
  // A hostile key (long, odd bytes) is listed against, not compared.
  const std::string huge = allowedOf("{\"run\": {\"" + std::string(5000, 'd') + "\": 1}}", "run." + std::string(5000, 'd'));
  EXPECT_EQ(huge.rfind("unknown field; allowed keys: ", 0), 0u) << huge.substr(0, 100);
}

}  // namespace
}  // namespace sandpile
