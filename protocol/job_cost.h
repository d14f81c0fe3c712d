// What a finished job cost, read from its results document (GET /jobs/{id}/results): shared
// by the server (a sweep's ETA from its finished children) and the study client (a part's
// core-hours). Only nlohmann::json here.
#pragma once

#include <nlohmann/json.hpp>

namespace sandpile {

// What one job cost [s of one worker] from its results: its wall seconds, and for a job
// resumed from a checkpoint its step loop scaled from its last attempt's steps to all its
// steps (the store keeps no earlier attempt's time). `estimated` counts the jobs scaled,
// `unknown` those resumed by a server that does not say from which step, or after their step
// loop (their last attempt only: its step loop's time is lost, and an earlier attempt's pile
// preparation too, unless another job built the pile).
double resultSeconds(const nlohmann::json& results, int& estimated, int& unknown);

}  // namespace sandpile
