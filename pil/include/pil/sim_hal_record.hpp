#pragma once
// A tick record (tick_record.hpp) and one node of the simulator's HAL (hal/sim): the inputs
// read from the node's mailboxes and port before its step, and a record's outputs applied to
// them as the node's own step would have left them. The PIL recorder reads with the first;
// the hosted-nodes lockstep sends the first to a node process and applies its answer with
// the second, so the simulator's port is the only copy of the node's port. Freestanding.
#include "hal/sim/sim_hal.hpp"
#include "pil/tick_record.hpp"

namespace swarm::pil {

// Clock, fix, scan, the port's counters and free transmit mailboxes, every frame waiting in
// its receive queue (oldest first). Call between Simulation::prepare_tick() and the step.
void inputs_from(const hal::sim::SimHal& node, TickInputs& in);

// Takes out.rx_taken frames from the port, sends out.tx in order and out.tx_refused more
// (refused: the port is full by then), commands the setpoint out.motion_commands times.
// False when the outputs do not fit the port (fewer frames waiting, a send the port refuses
// or accepts unlike the node's): the node and the simulator no longer agree.
bool apply_outputs(const TickOutputs& out, hal::sim::SimHal& node);

}  // namespace swarm::pil
