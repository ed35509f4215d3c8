#include "sim_host/scenario.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "fault_scenario.hpp"
#include "key_file.hpp"
#include "sim_host/firmware_parameters.hpp"
#include "sim_host/sha256.hpp"
#include "sim_host/world.hpp"
#include "text_escape.hpp"

namespace swarm::sim {

namespace {

using namespace std::string_view_literals;

// --- limits (scenarios/README.md documents each one and why) -------------------------------
constexpr std::uint32_t kMaxAgentsOnBus = 127;  // 7-bit node IDs and slots on the bus
constexpr double kMaxCoordinate_m = 5000.0;     // AgentPose PosX/PosY carry +-5242.88 m
constexpr double kMaxDuration_s = 1.0e5;
constexpr double kMaxSpeed_mps = 80.0;  // AgentMotion VelX/VelY carry +-81.91 m/s
constexpr double kMaxAccel_mps2 = 100.0;
constexpr double kMaxTurnRate_dps = 1000.0;
constexpr double kMaxSpacing_m = 100.0;
constexpr double kMaxSensorRange_m = 200.0;  // ObstacleReport Distance carries 0..204.75 m
constexpr double kMaxNoise_m = 100.0;
constexpr double kMaxVelocityNoise_mps = 10.0;
constexpr double kMaxSafeDist_m = 100.0;     // GapReport Width carries 0..102.375 m
constexpr double kMaxQueueSpacing_m = 25.5;  // ReshapeCommand Spacing carries 0..25.5 m
constexpr double kMaxTolerance_m = 100.0;
constexpr std::int64_t kMinBitrate = 10000;
constexpr std::int64_t kMaxBitrate = 1000000;
constexpr std::size_t kMaxInterfaceChars = 15;  // Linux IFNAMSIZ - 1

// --- schema ---------------------------------------------------------------------------------
struct TableSchema {
  std::string_view name;
  bool array_of_tables;
  std::vector<std::string_view> keys;
};

std::vector<std::string_view> firmware_keys() {
  std::vector<std::string_view> keys;
  for (const FirmwareParameter& p : firmware_parameters()) keys.push_back(p.key);
  return keys;
}

const std::vector<TableSchema>& schema() {
  static const std::vector<TableSchema> tables = {
      {"scenario", false, {"name", "description"}},
      {"run", false, {"duration_s", "step_ms", "seed", "algorithm"}},
      {"swarm",
       false,
       {"agents", "spacing_m", "v_angle_deg", "start", "heading_deg", "slot_reference"}},
      {"vehicle", false, {"max_speed_mps", "max_accel_mps2", "max_turn_rate_dps"}},
      {"mission", false, {"cruise_speed_mps", "route"}},
      {"sensor", false, {"range_m", "range_noise_m"}},
      {"localization", false, {"position_noise_m", "velocity_noise_mps"}},
      {"bus", false, {"bitrate_bps", "interface"}},
      {"dfrpsr", false, {"safe_dist_m", "queue_spacing_m", "slot_tolerance_m"}},
      {"firmware", false, firmware_keys()},
      {"safety", false, {"separation_m", "clearance_m"}},
      {"security", false, {"key_file"}},
      {"obstacle", true, {"name", "vertices"}},
      {"fault", true, fault_keys()},
  };
  return tables;
}

const TableSchema* find_schema(std::string_view name) {
  for (const TableSchema& t : schema()) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

// --- formatting -----------------------------------------------------------------------------
std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  // Keep a float recognisable as one: "5.0", not "5".
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string format_number(double v) {
  // Limits read better without a trailing ".0".
  if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e15) {
    return std::to_string(static_cast<long long>(v));
  }
  return format_double(v);
}

// A derived quantity, to 4 significant digits: "2", "0.4999", "11.47".
std::string format_measure(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// A value as the user wrote it, for "(got ...)".
std::string show(const toml::node& n) {
  if (const auto* s = n.as_string()) return "\"" + text::escaped(s->get(), 40) + "\"";
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* f = n.as_floating_point()) return format_double(f->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = n.as_array()) {
    return a->empty() ? "an empty array" : "an array of " + std::to_string(a->size());
  }
  if (n.is_table()) return "a table";
  if (n.is_date()) return "a date";
  if (n.is_time()) return "a time";
  if (n.is_date_time()) return "a date-time";
  return "an unknown value";
}

std::string got(const toml::node& n) {
  return " (got " + show(n) + ")";
}

std::uint32_t line_of(const toml::node& n) {
  return n.source().begin.line;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1);
  std::vector<std::size_t> cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// " (did you mean 'x'?)" when a known name is close to the unknown one.
std::string suggestion(std::string_view unknown, const std::vector<std::string_view>& known) {
  std::string_view best;
  std::size_t best_d = 3;  // at most two edits away
  for (std::string_view k : known) {
    const std::size_t d = edit_distance(unknown, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best.empty() ? std::string{} : " (did you mean '" + std::string(best) + "'?)";
}

// --- errors ---------------------------------------------------------------------------------
// A flag's value standing in for a key, as inserted into the document.
struct Inserted {
  const ScenarioOverride* from;
  bool overflow;  // an integer literal beyond 64 bits (inserted as a float)
};

class Reporter {
 public:
  explicit Reporter(const std::string& path) : path_(path) {}

  // "path:line: key: what", or "path: key: what" when there is no line to point at; for a key
  // a flag gave, "--flag TEXT: key what".
  [[noreturn]] void fail(std::uint32_t line, std::string_view key, std::string_view what) const {
    std::string m;
    if (const Inserted* o = inserted(key)) {
      m = o->from->flag + " " + text::quoted(o->from->text) + ": " + std::string(key) + " " +
          std::string(what);
      throw ScenarioError(m);
    }
    m = path_;
    if (line > 0) m += ":" + std::to_string(line);
    m += ": ";
    m += key;
    m += ": ";
    m += what;
    throw ScenarioError(m);
  }

  void add(const ScenarioOverride& o, bool overflow) { inserted_.push_back({&o, overflow}); }
  const Inserted* inserted(std::string_view key) const {
    for (auto it = inserted_.rbegin(); it != inserted_.rend(); ++it) {
      if (it->from->key == key) return &*it;
    }
    return nullptr;
  }

 private:
  const std::string& path_;
  std::vector<Inserted> inserted_;
};

struct Bound {
  double value;
  bool inclusive;
};

std::string range_text(Bound lo, Bound hi) {
  return std::string("must be ") + (lo.inclusive ? ">= " : "> ") + format_number(lo.value) +
         " and " + (hi.inclusive ? "<= " : "< ") + format_number(hi.value);
}

bool within(double v, Bound lo, Bound hi) {
  const bool above = lo.inclusive ? v >= lo.value : v > lo.value;
  const bool below = hi.inclusive ? v <= hi.value : v < hi.value;
  return above && below;  // false for NaN
}

// One table of the file (possibly absent). Readers return the default when the key is
// absent and throw on a wrong type or an out-of-range value.
class Section {
 public:
  Section(const Reporter& r, std::string name, const toml::table* t, std::uint32_t line)
      : r_(r), name_(std::move(name)), table_(t), line_(line) {}

  const std::string& name() const { return name_; }
  std::string key(std::string_view k) const { return name_ + "." + std::string(k); }
  const toml::node* find(std::string_view k) const { return table_ ? table_->get(k) : nullptr; }
  bool has(std::string_view k) const { return find(k) != nullptr; }

  // The key's line when present, else the table's line (0 when the table is absent too).
  std::uint32_t line(std::string_view k) const {
    const toml::node* n = find(k);
    return n ? line_of(*n) : line_;
  }

  [[noreturn]] void fail(std::string_view k, std::string_view what) const {
    r_.fail(line(k), key(k), what);
  }

  void require(std::string_view k) const {
    if (has(k)) return;
    if (table_) fail(k, "required key is missing");
    r_.fail(0, key(k), "required key is missing (there is no [" + name_ + "] table)");
  }

  double number(std::string_view k, double def, Bound lo, Bound hi) const {
    const toml::node* n = find(k);
    if (!n) return def;
    double v = 0.0;
    if (const auto* i = n->as_integer()) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = n->as_floating_point()) {
      v = f->get();
    } else {
      fail(k, "must be a number" + got(*n));
    }
    if (!std::isfinite(v)) fail(k, "must be a finite number" + got(*n));
    if (!within(v, lo, hi)) fail(k, range_text(lo, hi) + got(*n));
    return v;
  }

  std::int64_t integer(std::string_view k, std::int64_t def, std::int64_t lo,
                       std::int64_t hi) const {
    const toml::node* n = find(k);
    if (!n) return def;
    const std::string range =
        "must be between " + std::to_string(lo) + " and " + std::to_string(hi);
    if (const Inserted* o = r_.inserted(key(k)); o != nullptr && o->overflow) {
      fail(k, range + " (got " + text::quoted(o->from->text) + ")");
    }
    const auto* i = n->as_integer();
    if (!i) fail(k, "must be an integer" + got(*n));
    const std::int64_t v = i->get();
    if (v < lo || v > hi) fail(k, range + got(*n));
    return v;
  }

  std::string string(std::string_view k, std::string def) const {
    const toml::node* n = find(k);
    if (!n) return def;
    const auto* s = n->as_string();
    if (!s) fail(k, "must be a string" + got(*n));
    return s->get();
  }

  Vec2 point(std::string_view k, Vec2 def) const {
    const toml::node* n = find(k);
    return n ? read_point(r_, *n, key(k)) : def;
  }

  // [x, y], finite, inside the area the bus can describe.
  static Vec2 read_point(const Reporter& r, const toml::node& n, const std::string& key) {
    const auto* a = n.as_array();
    if (!a || a->size() != 2) r.fail(line_of(n), key, "must be a point [x, y]" + got(n));
    double xy[2] = {0.0, 0.0};
    for (std::size_t c = 0; c < 2; ++c) {
      const toml::node& e = *a->get(c);
      if (const auto* i = e.as_integer()) {
        xy[c] = static_cast<double>(i->get());
      } else if (const auto* f = e.as_floating_point()) {
        xy[c] = f->get();
      } else {
        r.fail(line_of(e), key, "coordinates must be numbers" + got(e));
      }
      if (!std::isfinite(xy[c])) r.fail(line_of(e), key, "coordinates must be finite" + got(e));
      if (std::abs(xy[c]) > kMaxCoordinate_m) {
        r.fail(line_of(e), key,
               "coordinates must be within +-" + format_number(kMaxCoordinate_m) + " m" + got(e));
      }
    }
    return {xy[0], xy[1]};
  }

 private:
  const Reporter& r_;
  std::string name_;
  const toml::table* table_;
  std::uint32_t line_;
};

constexpr Bound excl(double v) {
  return {v, false};
}
constexpr Bound incl(double v) {
  return {v, true};
}

// --- structure ------------------------------------------------------------------------------
// Every table and key of the document is one the schema knows, of the right shape.
void check_structure(const Reporter& r, const toml::table& root) {
  std::vector<std::string_view> table_names;
  for (const TableSchema& t : schema()) table_names.push_back(t.name);

  const auto check_keys = [&](const toml::table& t, const TableSchema& s,
                              const std::string& display) {
    for (auto&& [k, v] : t) {
      if (std::find(s.keys.begin(), s.keys.end(), k.str()) != s.keys.end()) continue;
      const std::string what = v.is_table() ? "unknown table" : "unknown key";
      r.fail(line_of(v), display + "." + std::string(k.str()), what + suggestion(k.str(), s.keys));
    }
  };

  for (auto&& [k, v] : root) {
    const std::string name(k.str());
    const TableSchema* s = find_schema(name);
    if (!s) {
      if (v.is_table() || v.is_array_of_tables()) {
        r.fail(line_of(v), "[" + name + "]", "unknown table" + suggestion(name, table_names));
      }
      r.fail(line_of(v), name,
             "unknown key at the top level (keys belong in a table such as [swarm])" +
                 suggestion(name, table_names));
    }
    if (s->array_of_tables) {
      if (!v.is_array_of_tables()) {
        r.fail(line_of(v), name, "must be an array of tables, written [[" + name + "]]" + got(v));
      }
      std::size_t index = 0;
      for (const toml::node& e : *v.as_array()) {
        check_keys(*e.as_table(), *s, name + "[" + std::to_string(index++) + "]");
      }
    } else {
      if (!v.is_table())
        r.fail(line_of(v), name, "must be a table, written [" + name + "]" + got(v));
      check_keys(*v.as_table(), *s, name);
    }
  }
}

Section section(const Reporter& r, const toml::table& root, std::string_view name) {
  const toml::node* n = root.get(name);
  const toml::table* t = n ? n->as_table() : nullptr;
  return Section(r, std::string(name), t, t ? line_of(*t) : 0);
}

// --- obstacles ------------------------------------------------------------------------------
bool segments_touch(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = cross(b - a, c - a);
  const double d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c);
  const double d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  // Touching or collinear overlap.
  const auto on = [](Vec2 p, Vec2 q, Vec2 x) {
    return std::min(p.x, q.x) <= x.x && x.x <= std::max(p.x, q.x) && std::min(p.y, q.y) <= x.y &&
           x.y <= std::max(p.y, q.y);
  };
  return (d1 == 0 && on(a, b, c)) || (d2 == 0 && on(a, b, d)) || (d3 == 0 && on(c, d, a)) ||
         (d4 == 0 && on(c, d, b));
}

Obstacle read_obstacle(const Reporter& r, const toml::table& t, std::size_t index) {
  const std::string name = "obstacle[" + std::to_string(index) + "]";
  const Section s(r, name, &t, line_of(t));
  Obstacle ob;
  ob.name = s.string("name", "");
  s.require("vertices");
  const toml::node& vn = *s.find("vertices");
  const auto* arr = vn.as_array();
  if (!arr) s.fail("vertices", "must be an array of points [[x, y], ...]" + got(vn));
  if (arr->size() < 3) {
    s.fail("vertices",
           "a polygon needs at least 3 vertices (got " + std::to_string(arr->size()) + ")");
  }
  std::vector<std::uint32_t> lines;
  for (std::size_t k = 0; k < arr->size(); ++k) {
    const toml::node& p = *arr->get(k);
    ob.vertices.push_back(
        Section::read_point(r, p, s.key("vertices") + "[" + std::to_string(k) + "]"));
    lines.push_back(line_of(p));
  }

  const std::size_t n = ob.vertices.size();
  const std::string vkey = s.key("vertices");
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t next = (k + 1) % n;
    if (ob.vertices[k] == ob.vertices[next]) {
      r.fail(lines[next], vkey,
             "vertices " + std::to_string(k) + " and " + std::to_string(next) +
                 " coincide (the polygon closes itself; do not repeat the first vertex)");
    }
  }
  double perimeter = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    perimeter += distance(ob.vertices[k], ob.vertices[(k + 1) % n]);
  const double area = 0.5 * std::abs(twice_signed_area(ob.vertices));
  if (!(area > 1e-9 * perimeter * perimeter)) {
    s.fail("vertices", "the polygon has no area (all vertices on one line; got area " +
                           format_measure(area) + " m^2)");
  }
  // Simple polygon: no two edges meet except neighbours at their shared vertex, and
  // neighbours do not fold back onto each other.
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 a = ob.vertices[k];
    const Vec2 b = ob.vertices[(k + 1) % n];
    const Vec2 c = ob.vertices[(k + 2) % n];
    if (cross(b - a, c - b) == 0.0 && dot(b - a, c - b) < 0.0) {
      r.fail(lines[(k + 1) % n], vkey,
             "edges " + std::to_string(k) + " and " + std::to_string((k + 1) % n) +
                 " fold back onto each other at vertex " + std::to_string((k + 1) % n));
    }
    for (std::size_t m = k + 2; m < n; ++m) {
      if (k == 0 && m == n - 1) continue;  // neighbours through vertex 0
      if (segments_touch(a, b, ob.vertices[m], ob.vertices[(m + 1) % n])) {
        r.fail(lines[m], vkey,
               "edges " + std::to_string(k) + " and " + std::to_string(m) +
                   " cross or touch (the polygon must be simple; edge k runs from vertex k to "
                   "k + 1)");
      }
    }
  }
  return ob;
}

// An integer literal: optional sign, decimal digits.
bool integer_literal(std::string_view t) {
  std::size_t i = (!t.empty() && (t[0] == '+' || t[0] == '-')) ? 1 : 0;
  if (i == t.size()) return false;
  for (; i < t.size(); ++i) {
    if (t[i] < '0' || t[i] > '9') return false;
  }
  return true;
}

// Puts each flag's value into the document in place of its key, typed as its text reads.
void insert_overrides(Reporter& r, toml::table& root, const std::vector<ScenarioOverride>& list) {
  for (const ScenarioOverride& o : list) {
    const std::size_t dot = o.key.find('.');
    const std::string table = o.key.substr(0, dot);
    const std::string key = o.key.substr(dot + 1);
    toml::node* t = root.get(table);
    if (t == nullptr) {
      root.insert_or_assign(table, toml::table{});
      t = root.get(table);
    }
    if (!t->is_table()) continue;  // check_structure() reports the file's mistake
    toml::table& tbl = *t->as_table();
    const std::string_view text = o.text;
    bool overflow = false;
    if (integer_literal(text)) {
      std::int64_t v = 0;
      const char* begin = text.data() + (text[0] == '+' ? 1 : 0);
      const auto res = std::from_chars(begin, text.data() + text.size(), v);
      if (res.ec == std::errc{}) {
        tbl.insert_or_assign(key, v);
        r.add(o, false);
        continue;
      }
      overflow = true;
    }
    double d = 0.0;
    const char* begin = text.data() + (!text.empty() && text[0] == '+' ? 1 : 0);
    const auto res = std::from_chars(begin, text.data() + text.size(), d);
    if (!text.empty() && res.ec == std::errc{} && res.ptr == text.data() + text.size()) {
      tbl.insert_or_assign(key, d);
    } else if (overflow) {
      tbl.insert_or_assign(key, std::numeric_limits<double>::infinity());
    } else {
      tbl.insert_or_assign(key, o.text);
    }
    r.add(o, overflow);
  }
}

}  // namespace

std::string interface_name_problem(std::string_view name) {
  if (name.empty() || name.size() > kMaxInterfaceChars) {
    return "must be 1 to 15 characters (Linux IFNAMSIZ)";
  }
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return "may hold only letters, digits, '_', '-' and '.'";
  }
  return {};
}

const char* to_string(Algorithm a) {
  switch (a) {
    case Algorithm::Dfrpsr:
      return "dfrpsr";
    case Algorithm::SenseAvoid:
      return "sense_avoid";
  }
  return "unknown";
}

Scenario parse_scenario(const std::string& toml_text, const std::string& path_for_errors,
                        std::uint32_t max_agents, const std::vector<ScenarioOverride>& overrides) {
  Reporter r(path_for_errors);
  toml::table root;
  try {
    root = toml::parse(toml_text, path_for_errors);
  } catch (const toml::parse_error& e) {
    const toml::source_position at = e.source().begin;
    // toml++ quotes the offending character raw, which may be any byte of the file.
    throw ScenarioError(path_for_errors + ":" + std::to_string(at.line) + ":" +
                        std::to_string(at.column) + ": " + text::escaped(e.description(), 200));
  }

  insert_overrides(r, root, overrides);
  check_structure(r, root);

  Scenario sc;
  sc.path = path_for_errors;
  sc.source_sha256 = sha256_hex(toml_text);

  // [scenario]
  const Section scen = section(r, root, "scenario");
  scen.require("name");
  sc.name = scen.string("name", "");
  if (sc.name.empty()) scen.fail("name", "must not be empty");
  sc.description = scen.string("description", sc.description);

  // [run]
  const Section run = section(r, root, "run");
  sc.duration_s = run.number("duration_s", sc.duration_s, excl(0), incl(kMaxDuration_s));
  sc.step_ms = static_cast<std::uint32_t>(run.integer("step_ms", sc.step_ms, 1, 255));
  // A run has llround(duration / step) ticks (planned_ticks()): at least one.
  if (sc.duration_s < 0.5e-3 * static_cast<double>(sc.step_ms)) {
    run.fail("duration_s", "must be at least half a step (run.step_ms " +
                               std::to_string(sc.step_ms) + "): the run would have no tick" +
                               (run.has("duration_s") ? got(*run.find("duration_s")) : ""));
  }
  sc.seed = static_cast<std::uint64_t>(run.integer("seed", static_cast<std::int64_t>(sc.seed), 0,
                                                   std::numeric_limits<std::int64_t>::max()));
  if (run.has("algorithm")) {
    const std::string alg = run.string("algorithm", "");
    if (alg == "dfrpsr") {
      sc.algorithm = Algorithm::Dfrpsr;
    } else if (alg == "sense_avoid") {
      sc.algorithm = Algorithm::SenseAvoid;
    } else {
      run.fail("algorithm", "must be \"dfrpsr\" or \"sense_avoid\"" + got(*run.find("algorithm")));
    }
  }

  // [swarm]
  const Section swarm = section(r, root, "swarm");
  swarm.require("agents");
  const std::uint32_t agent_limit = std::min(max_agents, kMaxAgentsOnBus);
  sc.agents = static_cast<std::uint32_t>(swarm.integer("agents", 0, 1, agent_limit));
  sc.spacing_m = swarm.number("spacing_m", sc.spacing_m, excl(0), incl(kMaxSpacing_m));
  sc.v_angle_deg = swarm.number("v_angle_deg", sc.v_angle_deg, excl(0), incl(90));
  sc.start = swarm.point("start", sc.start);
  sc.heading_deg = swarm.number("heading_deg", sc.heading_deg, incl(-360), incl(360));
  if (swarm.has("slot_reference")) {
    const std::string ref = swarm.string("slot_reference", "");
    if (ref == "leader") {
      sc.slot_reference = SlotReference::Leader;
    } else if (ref == "chained") {
      sc.slot_reference = SlotReference::Chained;
    } else {
      swarm.fail("slot_reference",
                 "must be \"leader\" or \"chained\"" + got(*swarm.find("slot_reference")));
    }
  }

  // [vehicle]
  const Section vehicle = section(r, root, "vehicle");
  sc.max_speed_mps =
      vehicle.number("max_speed_mps", sc.max_speed_mps, excl(0), incl(kMaxSpeed_mps));
  sc.max_accel_mps2 =
      vehicle.number("max_accel_mps2", sc.max_accel_mps2, excl(0), incl(kMaxAccel_mps2));
  sc.max_turn_rate_dps =
      vehicle.number("max_turn_rate_dps", sc.max_turn_rate_dps, excl(0), incl(kMaxTurnRate_dps));

  // [mission]
  const Section mission = section(r, root, "mission");
  sc.cruise_speed_mps =
      mission.number("cruise_speed_mps", sc.cruise_speed_mps, excl(0), incl(kMaxSpeed_mps));
  if (sc.cruise_speed_mps > sc.max_speed_mps) {
    const std::string what = "cruise_speed_mps " + format_number(sc.cruise_speed_mps) +
                             " exceeds vehicle.max_speed_mps " + format_number(sc.max_speed_mps);
    if (mission.has("cruise_speed_mps"))
      mission.fail("cruise_speed_mps", "must be <= vehicle.max_speed_mps (" + what + ")");
    vehicle.fail("max_speed_mps", "must be >= mission.cruise_speed_mps (" + what + ")");
  }
  mission.require("route");
  {
    const toml::node& rn = *mission.find("route");
    const auto* arr = rn.as_array();
    if (!arr) mission.fail("route", "must be an array of points [[x, y], ...]" + got(rn));
    if (arr->empty()) mission.fail("route", "needs at least one waypoint" + got(rn));
    for (std::size_t k = 0; k < arr->size(); ++k) {
      sc.route.push_back(Section::read_point(r, *arr->get(k),
                                             mission.key("route") + "[" + std::to_string(k) + "]"));
    }
  }

  // [sensor]
  const Section sensor = section(r, root, "sensor");
  sc.sensor_range_m = sensor.number("range_m", sc.sensor_range_m, excl(0), incl(kMaxSensorRange_m));
  sc.range_noise_m = sensor.number("range_noise_m", sc.range_noise_m, incl(0), incl(kMaxNoise_m));

  // [localization]
  const Section loc = section(r, root, "localization");
  sc.position_noise_m =
      loc.number("position_noise_m", sc.position_noise_m, incl(0), incl(kMaxNoise_m));
  sc.velocity_noise_mps =
      loc.number("velocity_noise_mps", sc.velocity_noise_mps, incl(0), incl(kMaxVelocityNoise_mps));

  // [bus]
  const Section bus = section(r, root, "bus");
  sc.bitrate_bps = static_cast<std::uint32_t>(
      bus.integer("bitrate_bps", sc.bitrate_bps, kMinBitrate, kMaxBitrate));
  sc.interface = bus.string("interface", sc.interface);
  if (const std::string problem = interface_name_problem(sc.interface); !problem.empty()) {
    bus.fail("interface", problem + got(*bus.find("interface")));
  }

  // [dfrpsr]
  const Section dfrpsr = section(r, root, "dfrpsr");
  sc.safe_dist_m = dfrpsr.number("safe_dist_m", sc.safe_dist_m, excl(0), incl(kMaxSafeDist_m));
  sc.queue_spacing_m =
      dfrpsr.number("queue_spacing_m", sc.queue_spacing_m, excl(0), incl(kMaxQueueSpacing_m));
  sc.slot_tolerance_m =
      dfrpsr.number("slot_tolerance_m", sc.slot_tolerance_m, excl(0), incl(kMaxTolerance_m));

  // [firmware]: the controller's tuning, AgentConfig's defaults
  const Section firmware = section(r, root, "firmware");
  for (const FirmwareParameter& p : firmware_parameters()) {
    const double def = p.get(sc);
    const double v =
        p.integer ? static_cast<double>(firmware.integer(p.key, static_cast<std::int64_t>(def),
                                                         static_cast<std::int64_t>(p.lo),
                                                         static_cast<std::int64_t>(p.hi)))
                  : firmware.number(p.key, def, {p.lo, p.lo_inclusive}, incl(p.hi));
    p.set(sc, v);
  }
  if (sc.offline_after_ms <= sc.heartbeat_period_ms) {
    const std::string what = "must be longer than firmware.heartbeat_period_ms (" +
                             std::to_string(sc.heartbeat_period_ms) +
                             "): every neighbour would go offline between two heartbeats";
    firmware.fail(firmware.has("offline_after_ms") ? "offline_after_ms" : "heartbeat_period_ms",
                  firmware.has("offline_after_ms")
                      ? what
                      : "must be shorter than firmware.offline_after_ms (" +
                            std::to_string(sc.offline_after_ms) + ")");
  }

  // [safety]
  const Section safety = section(r, root, "safety");
  sc.separation_m = safety.number("separation_m", sc.separation_m, incl(0), incl(kMaxSpacing_m));
  sc.clearance_m = safety.number("clearance_m", sc.clearance_m, incl(0), incl(kMaxSpacing_m));

  // [security]
  const Section security = section(r, root, "security");
  if (security.has("key_file")) {
    sc.key_file = security.string("key_file", "");
    if (sc.key_file.empty()) security.fail("key_file", "must not be empty");
    std::filesystem::path key_path(sc.key_file);
    if (key_path.is_relative()) {
      key_path = std::filesystem::path(path_for_errors).parent_path() / key_path;
    }
    std::string problem;
    if (!keys::read_key_file(key_path.string(), sc.swarm_key, problem)) {
      security.fail("key_file", problem);
    }
    sc.has_swarm_key = true;
  }

  // [[obstacle]]
  if (const toml::node* obs = root.get("obstacle")) {
    std::size_t index = 0;
    for (const toml::node& e : *obs->as_array()) {
      Obstacle ob = read_obstacle(r, *e.as_table(), index);
      for (std::size_t k = 0; k < sc.obstacles.size(); ++k) {
        if (!ob.name.empty() && sc.obstacles[k].name == ob.name) {
          r.fail(line_of(*e.as_table()->get("name")),
                 "obstacle[" + std::to_string(index) + "].name",
                 "is already the name of obstacle[" + std::to_string(k) + "]" +
                     got(*e.as_table()->get("name")));
        }
      }
      sc.obstacles.push_back(std::move(ob));
      ++index;
    }
  }

  // [[fault]] (fault_scenario.cpp)
  if (const toml::node* faults = root.get("fault")) {
    const FaultReadContext ctx{[&r](std::uint32_t line, const std::string& key,
                                    const std::string& what) { r.fail(line, key, what); },
                               [](const toml::node& n) { return got(n); }, sc.agents,
                               kMaxDuration_s};
    sc.faults = read_faults(*faults->as_array(), ctx);
  }

  // --- consistency: the run must not start in violation of its own safety bounds ---------
  if (sc.queue_spacing_m < sc.separation_m) {
    const std::string what = "queue_spacing_m " + format_number(sc.queue_spacing_m) +
                             " is below safety.separation_m " + format_number(sc.separation_m) +
                             ": the queue would break the separation bound";
    if (dfrpsr.has("queue_spacing_m")) dfrpsr.fail("queue_spacing_m", what);
    safety.fail("separation_m", what);
  }
  std::vector<Vec2> starts;
  for (std::size_t i = 0; i < sc.agents; ++i) starts.push_back(start_position(sc, i));
  for (std::size_t i = 0; i < starts.size(); ++i) {
    for (std::size_t j = i + 1; j < starts.size(); ++j) {
      const double d = distance(starts[i], starts[j]);
      if (d < sc.separation_m) {
        const std::string what = "the starting V puts agents " + std::to_string(i + 1) + " and " +
                                 std::to_string(j + 1) + " " + format_measure(d) +
                                 " m apart, closer than safety.separation_m " +
                                 format_number(sc.separation_m);
        if (swarm.has("spacing_m")) swarm.fail("spacing_m", what);
        if (swarm.has("v_angle_deg")) swarm.fail("v_angle_deg", what);
        safety.fail("separation_m", what);
      }
    }
  }
  for (std::size_t k = 0; k < sc.obstacles.size(); ++k) {
    const Obstacle& ob = sc.obstacles[k];
    const std::uint32_t line = line_of(*root.get("obstacle")->as_array()->get(k));
    for (std::size_t i = 0; i < starts.size(); ++i) {
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t v = 0; v < ob.vertices.size(); ++v) {
        d = std::min(d, distance_to_segment(starts[i], ob.vertices[v],
                                            ob.vertices[(v + 1) % ob.vertices.size()]));
      }
      const bool inside = inside_polygon(starts[i], ob.vertices);
      if (inside || d < sc.clearance_m) {
        r.fail(line, "obstacle[" + std::to_string(k) + "]",
               "agent " + std::to_string(i + 1) + " starts " +
                   (inside ? std::string("inside it")
                           : format_measure(d) + " m from it, closer than safety.clearance_m " +
                                 format_number(sc.clearance_m)));
      }
    }
  }

  return sc;
}

Scenario load_scenario(const std::string& path, std::uint32_t max_agents,
                       const std::vector<ScenarioOverride>& overrides) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ScenarioError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::string text;
  char buf[8192];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) throw ScenarioError(path + ": cannot read (" + std::strerror(err) + ")");
  return parse_scenario(text, path, max_agents, overrides);
}

}  // namespace swarm::sim
