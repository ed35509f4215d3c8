#pragma once
// The firmware's Diagnostics as JSON: the one serialisation, used by metrics.json
// (agent_diagnostics) and by a hosted node's report (node_N.json "firmware"). Every counter of
// fw::Diagnostics under its own name (leader_lost and separation_infeasible count steps:
// leader_lost_steps, separation_infeasible_steps), rx_rejected by decoder status name with the
// statuses that occurred only, and rejected_total.
#include <nlohmann/json.hpp>

#include "firmware/diagnostics.hpp"
#include "firmware/frame_security.hpp"

namespace swarm::sim {

nlohmann::json diagnostics_json(const fw::Diagnostics& d);

// A keyed agent's frame security (metrics.json agent_diagnostics[].security): every open and
// seal result by name (FrameSecurity's counters), the link's and broadcast's totals, and the
// ID-conflict state.
nlohmann::json security_json(const fw::FrameSecurityReport& s, const fw::Diagnostics& d);

}  // namespace swarm::sim
