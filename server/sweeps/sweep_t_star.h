// The paper's T* for a sweep's results table (§5.1, Fig. aTaTs). The paper measures T_a and
// f(w) at T = 80 ("Our numerical results with k_a = 0.05 show that T_a is around 5.0 for
// w = 20, 40, 80 and 160 when (H, T) = (20, 80)"; f(w) "for (H, T) = (20, 80)"), forms
// T* = T_a / f(w) once per table width, and plots alpha of every T against T / T*
// (= T_s / T_a with the T = 80 values). So here: the rows are grouped by the values of every
// axis other than the feed interval (each w, and whatever else the grid varies); each group's
// T* is the T_a and f(w) of its row at T = reference_interval; every row of the group gets
// T / T*. A group without that row, or whose row has no T_a or f(w) yet, gets no T* and says
// why, instead of taking another T's. Pure: JSON in, JSON out.
#pragma once

#include <nlohmann/json.hpp>

#include "sweep.h"  // kTStarReferenceInterval

namespace sandpile {

// `results` as SweepService::results() makes it ({"axes": [...], "rows": [{"point",
// "parameters", "T_a": {"value"}, "f_w": {"value"}, "messages", ...}]}) with, added:
// - per row: "T_star_reference", the T* [sqrt(d/g)] of its group, and "T_over_T_star" =
//   T / T* [1], both null when the group has no T* (a "T_over_T_star: ..." line in its
//   "messages" says why);
// - "t_star_reference_interval": reference_interval;
// - "t_star_references": one entry per group in the order of the rows: {"parameters" (the
//   group's values of the other axes), "point" (its reference row's point, null when none),
//   "feed_interval", "T_a", "f_w", "T_star" (null when not known), "message" (why, or null)}.
// T of a row is its scene.feed.interval when that is an axis, else base_feed_interval; it is
// the reference when within 1e-9 relative of reference_interval.
nlohmann::json withTStarReference(nlohmann::json results, double base_feed_interval, double reference_interval);

}  // namespace sandpile
