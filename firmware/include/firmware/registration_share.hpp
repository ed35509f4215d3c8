#pragma once
// The leader's Turn-Back registration share of one step in a keyed swarm (issue 12; docs/MCU.md
// "Keyed frames"). The registration is spread over steps in work units
// (AgentConfig::registration_work_per_step, Registration::run). A keyed swarm's link also
// computes one AES-128 block for every frame it opens (its CMAC tag), and a 64-agent swarm
// brings about 27 frames a step: that work comes off the registration's share of the same
// step, so that a step that opened many frames does less of the registration and the step's
// total stays within the budget. A classic swarm opens no keyed frame: its share stays
// registration_work_per_step, and its runs are unchanged.
//
// Only authentic frames count: a forged, replayed or stale frame leaves the pacing, and so the
// trajectory, as it is without the attacker (the attack tests compare them). Integers only: the
// same on the host and the target, so that the simulation and the Cortex-M replay stay the
// same bits.
#include <cstdint>

#include "firmware/agent_config.hpp"

namespace swarm::fw {

// Work units charged per authentic frame opened in the step. An opened frame costs about
// 1 000 Cortex-M4F instructions in the step (mcu.frame_meter: 936 for the open itself); a work
// unit costs 6 to 16 depending on the stage (12.4 over the worst step's share at 63 points,
// mcu.registration_work_meter). Charged at 8.3 instructions a unit, not at the average, because
// the stages a share runs vary from step to step: at 88 units (the average rate) the keyed
// leader's worst step at 64 agents was still 225 960 instructions, above the 224 000 target
// (h/wire3, mcu.step_budget_keyed_max).
inline constexpr std::uint32_t kRegistrationWorkPerAuthenticFrame = 120;

// The registration's share of a step in which the link opened `authentic_frames` authentic
// keyed frames; at least one unit, so that Registration::run() still does one piece and the
// Turn-Back ends.
constexpr std::uint32_t registration_share(const AgentConfig& c, std::uint32_t authentic_frames) {
  const std::uint64_t taken =
      std::uint64_t{authentic_frames} * std::uint64_t{kRegistrationWorkPerAuthenticFrame};
  if (taken >= c.registration_work_per_step) return 1u;
  return c.registration_work_per_step - static_cast<std::uint32_t>(taken);
}

}  // namespace swarm::fw
