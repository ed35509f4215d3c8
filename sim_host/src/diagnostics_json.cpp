#include "sim_host/diagnostics_json.hpp"

#include "can_protocol/status.hpp"

namespace swarm::sim {

nlohmann::json diagnostics_json(const fw::Diagnostics& d) {
  nlohmann::json rejected = nlohmann::json::object();
  for (std::uint8_t k = 1; k < can::kStatusCount; ++k) {
    if (d.rx_rejected[k] != 0)
      rejected[can::to_string(static_cast<can::Status>(k))] = d.rx_rejected[k];
  }
  // Failsafe states by reason name (can::kFailsafeNames): steps held and times entered.
  nlohmann::json failsafe = nlohmann::json::object();
  for (std::size_t k = 1; k < can::kFailsafeReasonCount; ++k) {
    failsafe[can::kFailsafeNames[k].name] = {{"steps", d.failsafe_steps[k]},
                                             {"entries", d.failsafe_entries[k]}};
  }
  return {{"steps", d.steps},
          {"overruns", d.overruns},
          {"repeated_ticks", d.repeated_ticks},
          {"rx_frames", d.rx_frames},
          {"rx_accepted", d.rx_accepted},
          {"rx_rejected", rejected},
          {"rx_own_id", d.rx_own_id},
          {"rx_foreign_id", d.rx_foreign_id},
          {"rx_not_for_agents", d.rx_not_for_agents},
          {"rx_repeated", d.rx_repeated},
          {"rx_lost", d.rx_lost},
          {"rx_resync", d.rx_resync},
          {"rx_backlog", d.rx_backlog},
          {"tx_frames", d.tx_frames},
          {"tx_refused", d.tx_refused},
          {"encode_errors", d.encode_errors},
          {"localization_invalid", d.localization_invalid},
          {"leader_lost_steps", d.leader_lost},
          {"leader_elections", d.leader_elections},
          {"leader_yields", d.leader_yields},
          {"leader_take_overs", d.leader_take_overs},
          {"separation_infeasible_steps", d.separation_infeasible},
          {"failsafe", failsafe},
          {"rejected_total", d.rejected_total()}};
}

nlohmann::json security_json(const fw::FrameSecurityReport& s, const fw::Diagnostics& d) {
  const fw::FrameSecurityCounters& c = s.counters;
  nlohmann::json opened = nlohmann::json::object();
  for (std::size_t k = 0; k < fw::kOpenResultCount; ++k) {
    opened[fw::to_string(static_cast<fw::OpenResult>(k))] = c.opened[k];
  }
  nlohmann::json sealed = nlohmann::json::object();
  for (std::size_t k = 0; k < fw::kSealResultCount; ++k) {
    sealed[fw::to_string(static_cast<fw::SealResult>(k))] = c.sealed[k];
  }
  return {{"opened", opened},
          {"sealed", sealed},
          {"rejected", c.rejected()},
          {"rx_unauthentic", d.rx_unauthentic},
          {"tx_unsealed", d.tx_unsealed},
          {"id_conflict", s.id_conflict},
          {"id_conflict_keyed", c.id_conflict_keyed},
          {"id_conflict_forged", c.id_conflict_forged}};
}

}  // namespace swarm::sim
