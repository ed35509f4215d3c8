#include "pil/pil_runner.hpp"

namespace swarm::pil {

RunStatus PilRunner::finish(Writer& w, const Platform& platform, RunStatus status) {
  trailer_.stack_used_bytes = platform.stack_used_bytes();
  trailer_.status = status;
  write_result_trailer(w, trailer_);
  if (!w.flush()) trailer_.status = RunStatus::WriteFailed;
  return trailer_.status;
}

RunStatus PilRunner::run(ByteSource& trace, ByteSink& result, Platform& platform,
                         ControllerStorage& storage, const can::AesKey* key) {
  Reader r(trace, in_buf_, sizeof in_buf_);
  Writer w(result, out_buf_, sizeof out_buf_);
  trailer_ = ResultTrailer{};

  const bool header_ok = read_trace_header(r, header_, config_);
  ResultHeader rh;
  rh.agent_id = header_ok ? config_.id : std::uint8_t{0};
  rh.config_digest = header_ok ? agent_config_digest(config_) : 0u;
  rh.tick_count = header_ok ? header_.tick_count : 0u;
  rh.tick_period_us = header_ok ? header_.tick_period_us : 0u;
  rh.meter_hz = platform.meter_hz();
  write_result_header(w, rh);
  if (!header_ok) return finish(w, platform, RunStatus::BadTrace);
  if (!supported(header_, config_)) return finish(w, platform, RunStatus::UnsupportedTrace);

  if (key != nullptr) security_.emplace(*key, config_.id, config_.agent_count);
  runner_.emplace(config_, header_.tick_period_us, storage, security_ ? &*security_ : nullptr);

  RunStatus status = RunStatus::Ok;
  for (std::uint32_t t = 0; t < header_.tick_count; ++t) {
    if (!read_inputs(r, inputs_) || !read_outputs(r, expected_)) {
      status = RunStatus::BadTrace;
      break;
    }
    const std::uint32_t counts = runner_->step(inputs_, actual_, &platform);

    if (!same_outputs(actual_, expected_)) {
      if (trailer_.mismatched_ticks == 0) trailer_.first_mismatch_tick = inputs_.tick;
      ++trailer_.mismatched_ticks;
    }
    if (counts > trailer_.max_step_counts) trailer_.max_step_counts = counts;
    ++trailer_.ticks;
    write_result_record(w, inputs_.tick, actual_, counts);
    if (!w.ok()) {
      status = RunStatus::WriteFailed;
      break;
    }
  }
  runner_.reset();
  security_.reset();
  return finish(w, platform, status);
}

}  // namespace swarm::pil
