// Extending a sweep with new replicas (sweep.h, "replica_offset"): the same request again gives
// the same children bit for bit; with replica_offset = N its replicas are N, N+1, ..., the
// children a single sweep of N + replicas replicas would have had there, none of them a child
// of the first sweep.
#include "sweep.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace sandpile {
namespace {

using json = nlohmann::json;

json twoPointRequest(int replicas) {
  return {{"base", {{"scene", {{"table_width", 8}}}, {"run", {{"duration", 60}, {"transient", 10}, {"seed", 11}}},
                    {"analysis", {{"spectrum", {{"segment_length", 20}}}, {"fit", {{"f_lo", 0.1}, {"f_hi", 2}}}}}}},
          {"grid", {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}},
          {"replicas", replicas}};
}

std::string errorsOf(const SweepPlanResult& r) {
  std::string text;
  for (const FieldError& e : r.errors) text += e.path + ": " + e.value + "; " + e.allowed + "\n";
  return text;
}

TEST(SweepReplicaOffset, NewReplicasAreTheLaterReplicasOfOneLargerSweep) {
  const SweepPlanResult first = planSweep(twoPointRequest(3));
  ASSERT_TRUE(first.ok()) << errorsOf(first);
  json more = twoPointRequest(2);
  more["replica_offset"] = 3;
  const SweepPlanResult second = planSweep(more);
  ASSERT_TRUE(second.ok()) << errorsOf(second);
  const SweepPlanResult whole = planSweep(twoPointRequest(5));
  ASSERT_TRUE(whole.ok()) << errorsOf(whole);
  ASSERT_EQ(second.plan.children.size(), 4u);
  ASSERT_EQ(whole.plan.children.size(), 10u);

  std::set<std::string> firstSpecs;
  for (const SweepChild& c : first.plan.children) firstSpecs.insert(c.spec_json);
  for (const SweepChild& c : second.plan.children) {
    EXPECT_GE(c.replica, 3);
    EXPECT_LE(c.replica, 4);
    EXPECT_FALSE(firstSpecs.count(c.spec_json)) << "replica " << c.replica << " repeats a child of the first sweep";
    // The child the five-replica sweep has at the same point and replica (point-major).
    const SweepChild& same = whole.plan.children.at(static_cast<std::size_t>(c.point * 5 + c.replica));
    EXPECT_EQ(same.replica, c.replica);
    EXPECT_EQ(c.spec_json, same.spec_json);
  }
  // The first sweep's children are the five-replica sweep's first three of each point.
  for (const SweepChild& c : first.plan.children)
    EXPECT_EQ(c.spec_json, whole.plan.children.at(static_cast<std::size_t>(c.point * 5 + c.replica)).spec_json);
  // Kept in the stored request only when not 0, so that an old request is stored as before.
  EXPECT_EQ(second.plan.request.at("replica_offset"), 3);
  EXPECT_FALSE(first.plan.request.contains("replica_offset"));
  json zero = twoPointRequest(3);
  zero["replica_offset"] = 0;
  EXPECT_EQ(planSweep(zero).plan.request, first.plan.request);
}

TEST(SweepReplicaOffset, PerReplicaPilesFollowTheOffset) {
  json more = twoPointRequest(1);
  more["pile_seeds"] = "per_replica";
  more["replica_offset"] = 7;
  const SweepPlanResult r = planSweep(more);
  ASSERT_TRUE(r.ok()) << errorsOf(r);
  for (const SweepChild& c : r.plan.children) {
    ASSERT_TRUE(c.config.scene.pile.seed.has_value());
    EXPECT_EQ(*c.config.scene.pile.seed, pileReplicaSeed(11, 7));
  }
}

}  // namespace
}  // namespace sandpile
