#include "fault_scenario.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace swarm::sim {

namespace {

struct KindSpec {
  std::string_view name;
  FaultKind kind;
  std::vector<std::string_view> keys;  // beyond kind, nodes, from_s, until_s
};

const std::vector<KindSpec>& kinds() {
  static const std::vector<KindSpec> k = {
      {"frame_loss",
       FaultKind::FrameLoss,
       {"model", "loss", "p_enter_burst", "p_leave_burst", "loss_in_burst", "loss_outside",
        "senders"}},
      {"tx_silent", FaultKind::TxSilent, {}},
      {"crash", FaultKind::Crash, {"vehicle", "hold_s"}},
      {"babble", FaultKind::Babble, {"id", "extended", "dlc", "interval_ms"}},
      {"bus_errors", FaultKind::BusErrors, {"error_rate", "restart_ms"}},
      {"bus_off", FaultKind::BusOff, {}},
      {"range_dropout", FaultKind::RangeDropout, {}},
      {"fix_dropout", FaultKind::FixDropout, {}},
      {"fix_bias", FaultKind::FixBias, {"bias_m"}},
  };
  return k;
}

constexpr double kMaxBias_m = 1000.0;
constexpr double kMaxHold_s = 600.0;
constexpr double kMaxInterval_ms = 60000.0;
constexpr double kMaxRestart_ms = 60000.0;

std::string number_text(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

class Entry {
 public:
  Entry(const FaultReadContext& ctx, const toml::table& t, std::size_t index)
      : ctx_(ctx), t_(t), name_("fault[" + std::to_string(index) + "]") {}

  std::string key(std::string_view k) const { return name_ + "." + std::string(k); }
  const toml::node* find(std::string_view k) const { return t_.get(k); }
  std::uint32_t line(std::string_view k) const {
    const toml::node* n = find(k);
    return n ? n->source().begin.line : t_.source().begin.line;
  }
  [[noreturn]] void fail(std::string_view k, const std::string& what) const {
    ctx_.fail(line(k), key(k), what);
    throw std::logic_error("FaultReadContext::fail returned");
  }
  std::string got(std::string_view k) const { return ctx_.got(*find(k)); }

  std::optional<double> number(std::string_view k, double lo, bool lo_incl, double hi) const {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    double v = 0.0;
    if (const auto* i = n->as_integer()) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = n->as_floating_point()) {
      v = f->get();
    } else {
      fail(k, "must be a number" + got(k));
    }
    if (!std::isfinite(v)) fail(k, "must be a finite number" + got(k));
    if (!(lo_incl ? v >= lo : v > lo) || !(v <= hi)) {
      fail(k, std::string("must be ") + (lo_incl ? ">= " : "> ") + number_text(lo) +
                  " and <= " + number_text(hi) + got(k));
    }
    return v;
  }
  double required_number(std::string_view k, double lo, bool lo_incl, double hi) const {
    const std::optional<double> v = number(k, lo, lo_incl, hi);
    if (!v) fail(k, "required key is missing (a " + kind_name() + " fault needs it)");
    return *v;
  }
  std::optional<std::int64_t> integer(std::string_view k, std::int64_t lo, std::int64_t hi) const {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    const auto* i = n->as_integer();
    if (!i) fail(k, "must be an integer" + got(k));
    if (i->get() < lo || i->get() > hi) {
      fail(k, "must be between " + std::to_string(lo) + " and " + std::to_string(hi) + got(k));
    }
    return i->get();
  }
  std::optional<std::string> string(std::string_view k) const {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    const auto* s = n->as_string();
    if (!s) fail(k, "must be a string" + got(k));
    return s->get();
  }
  std::optional<bool> boolean(std::string_view k) const {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    const auto* b = n->as_boolean();
    if (!b) fail(k, "must be true or false" + got(k));
    return b->get();
  }

  std::string kind_name() const { return kind_ ? std::string(kind_->name) : "fault"; }
  void set_kind(const KindSpec* k) { kind_ = k; }

 private:
  const FaultReadContext& ctx_;
  const toml::table& t_;
  std::string name_;
  const KindSpec* kind_ = nullptr;
};

// A set of agent IDs under `key` (nodes, senders): one ID, a list of IDs, or "all".
std::vector<std::uint32_t> read_nodes(const Entry& e, std::uint32_t agents,
                                      std::string_view key = "nodes") {
  const toml::node* n = e.find(key);
  if (!n) e.fail(key, "required key is missing (a list of agent IDs, or \"all\")");
  std::vector<std::uint32_t> ids;
  if (const auto* s = n->as_string()) {
    if (s->get() != "all") e.fail(key, "must be a list of agent IDs or \"all\"" + e.got(key));
    for (std::uint32_t id = 1; id <= agents; ++id) ids.push_back(id);
    return ids;
  }
  toml::array single;
  const auto* a = n->as_array();
  if (n->is_integer()) {  // one agent: nodes = 3
    single.push_back(*n->as_integer());
    a = &single;
  }
  if (!a) e.fail(key, "must be an agent ID, a list of agent IDs or \"all\"" + e.got(key));
  if (a->empty()) e.fail(key, "names no agent (got an empty array)");
  for (const toml::node& v : *a) {
    const auto* i = v.as_integer();
    if (!i || i->get() < 1 || i->get() > static_cast<std::int64_t>(agents)) {
      e.fail(key, "agent IDs must be integers between 1 and swarm.agents (" +
                      std::to_string(agents) + ")" + " (got " +
                      (i ? std::to_string(i->get()) : std::string("a non-integer")) + ")");
    }
    const auto id = static_cast<std::uint32_t>(i->get());
    if (std::find(ids.begin(), ids.end(), id) != ids.end()) {
      e.fail(key, "names agent " + std::to_string(id) + " twice");
    }
    ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

Fault read_fault(Entry& e, const toml::table& t, const FaultReadContext& ctx) {
  Fault f;
  f.line = t.source().begin.line;
  const std::optional<std::string> kind = e.string("kind");
  std::string names;
  for (const KindSpec& k : kinds())
    names += (names.empty() ? "\"" : ", \"") + std::string(k.name) + "\"";
  if (!kind) e.fail("kind", "required key is missing (one of " + names + ")");
  const KindSpec* spec = nullptr;
  for (const KindSpec& k : kinds()) {
    if (k.name == *kind) spec = &k;
  }
  if (!spec) e.fail("kind", "must be one of " + names + e.got("kind"));
  e.set_kind(spec);
  f.kind = spec->kind;

  // Keys of another kind are mistakes, not ignored.
  for (auto&& [k, v] : t) {
    const std::string_view name = k.str();
    if (name == "kind" || name == "nodes" || name == "from_s" || name == "until_s") continue;
    if (std::find(spec->keys.begin(), spec->keys.end(), name) == spec->keys.end()) {
      std::string own;
      for (std::string_view s : spec->keys) own += (own.empty() ? "" : ", ") + std::string(s);
      e.fail(name, "is not a key of a " + std::string(spec->name) + " fault (" +
                       (own.empty() ? std::string("it takes only kind, nodes, from_s, until_s")
                                    : "its own keys: " + own) +
                       ")");
    }
  }

  f.nodes = read_nodes(e, ctx.agents);
  f.from_s = e.number("from_s", 0.0, true, ctx.max_time_s).value_or(0.0);
  if (const std::optional<double> u = e.number("until_s", 0.0, false, ctx.max_time_s)) {
    if (*u <= f.from_s) {
      e.fail("until_s", "must be after from_s (" + number_text(f.from_s) + ")" + e.got("until_s"));
    }
    f.until_s = *u;
  }

  switch (f.kind) {
    case FaultKind::FrameLoss: {
      const std::string model = e.string("model").value_or("random");
      if (model == "random") {
        f.model = LossModel::Random;
        for (std::string_view k :
             {"p_enter_burst", "p_leave_burst", "loss_in_burst", "loss_outside"}) {
          if (e.find(k))
            e.fail(k, "belongs to model = \"burst\" (this fault's model is \"random\")");
        }
        f.loss = e.required_number("loss", 0.0, true, 1.0);
      } else if (model == "burst") {
        f.model = LossModel::Burst;
        if (e.find("loss")) {
          e.fail("loss",
                 "belongs to model = \"random\"; a burst fault's mean loss follows from "
                 "p_enter_burst, p_leave_burst, loss_in_burst and loss_outside");
        }
        f.p_enter_burst = e.required_number("p_enter_burst", 0.0, false, 1.0);
        f.p_leave_burst = e.required_number("p_leave_burst", 0.0, false, 1.0);
        f.loss_in_burst = e.number("loss_in_burst", 0.0, true, 1.0).value_or(1.0);
        f.loss_outside = e.number("loss_outside", 0.0, true, 1.0).value_or(0.0);
      } else {
        e.fail("model", "must be \"random\" or \"burst\"" + e.got("model"));
      }
      if (e.find("senders")) f.senders = read_nodes(e, ctx.agents, "senders");
      break;
    }
    case FaultKind::Crash: {
      if (e.find("until_s")) {
        e.fail("until_s",
               "a crashed controller does not come back (use tx_silent for a node "
               "that falls silent and returns)");
      }
      const std::string v = e.string("vehicle").value_or("hover");
      if (v == "hover") {
        f.vehicle = CrashedVehicle::Hover;
      } else if (v == "last_setpoint") {
        f.vehicle = CrashedVehicle::LastSetpoint;
      } else {
        e.fail("vehicle", "must be \"hover\" or \"last_setpoint\"" + e.got("vehicle"));
      }
      f.hold_s = e.number("hold_s", 0.0, true, kMaxHold_s).value_or(f.hold_s);
      if (f.vehicle == CrashedVehicle::LastSetpoint && e.find("hold_s")) {
        e.fail("hold_s", "applies to vehicle = \"hover\" only (last_setpoint holds for good)");
      }
      break;
    }
    case FaultKind::Babble: {
      f.babble_frame.extended = e.boolean("extended").value_or(true);
      const std::int64_t max_id = f.babble_frame.extended ? 0x1FFFFFFF : 0x7FF;
      const std::optional<std::int64_t> id = e.integer("id", 0, max_id);
      if (!id) e.fail("id", "required key is missing (the identifier it floods, e.g. 0)");
      f.babble_frame.id = static_cast<std::uint32_t>(*id);
      f.babble_frame.dlc = static_cast<std::uint8_t>(e.integer("dlc", 0, 8).value_or(8));
      f.interval_ms = e.number("interval_ms", 0.0, true, kMaxInterval_ms).value_or(0.0);
      break;
    }
    case FaultKind::BusErrors:
      f.error_rate = e.required_number("error_rate", 0.0, false, 1.0);
      f.restart_ms = e.number("restart_ms", 0.0, true, kMaxRestart_ms).value_or(f.restart_ms);
      break;
    case FaultKind::FixBias: {
      const toml::node* b = e.find("bias_m");
      if (!b) e.fail("bias_m", "required key is missing (the offset [dx, dy] in metres)");
      const auto* a = b->as_array();
      if (!a || a->size() != 2) e.fail("bias_m", "must be an offset [dx, dy]" + e.got("bias_m"));
      double xy[2] = {0.0, 0.0};
      for (std::size_t c = 0; c < 2; ++c) {
        const toml::node& v = *a->get(c);
        if (const auto* i = v.as_integer()) {
          xy[c] = static_cast<double>(i->get());
        } else if (const auto* fl = v.as_floating_point()) {
          xy[c] = fl->get();
        } else {
          e.fail("bias_m", "components must be numbers" + ctx.got(v));
        }
        if (!std::isfinite(xy[c]) || std::abs(xy[c]) > kMaxBias_m) {
          e.fail("bias_m", "components must be finite and within +-" + number_text(kMaxBias_m) +
                               " m" + ctx.got(v));
        }
      }
      f.bias = {xy[0], xy[1]};
      break;
    }
    default:
      break;
  }
  return f;
}

}  // namespace

const std::vector<std::string_view>& fault_keys() {
  static const std::vector<std::string_view> keys = [] {
    std::vector<std::string_view> k = {"kind", "nodes", "from_s", "until_s"};
    for (const KindSpec& s : kinds()) {
      for (std::string_view name : s.keys) {
        if (std::find(k.begin(), k.end(), name) == k.end()) k.push_back(name);
      }
    }
    return k;
  }();
  return keys;
}

std::vector<Fault> read_faults(const toml::array& entries, const FaultReadContext& ctx) {
  std::vector<Fault> faults;
  std::size_t index = 0;
  for (const toml::node& n : entries) {
    const toml::table& t = *n.as_table();
    Entry e(ctx, t, index++);
    faults.push_back(read_fault(e, t, ctx));
  }
  return faults;
}

}  // namespace swarm::sim
