#pragma once
// Turn-Back's point set registration (the paper's Section "Turn-Back Function", eq. (1),
// Algorithm 4): thin-plate-spline robust point matching, TPS-RPM (Chui & Rangarajan), with
// deterministic annealing, hardened at the end into a one-to-one assignment of the agents
// (source points X = CShape) to the V slots (target points V = TShape). docs/REGISTRATION.md
// describes the algorithm, its parameters, cost and measured quality.
//
// Everything is bounded by kMaxAgents and lives inside the object (no heap, nothing large on
// the stack). run() spreads the work over as many calls as the caller likes, metered in work
// units (about one inner-loop multiply-add each; an exp or log counts kTranscendentalWork),
// so a control step's share is bounded by its budget whatever the swarm size: every call does
// at most max(budget, max_chunk_work(k)) units. Any split gives the same bits as one call.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/capacities.hpp"

namespace swarm::fw {

struct RegistrationParams {
  // Temperatures: squared distances are divided by them. > 0: in m^2. 0: automatic.
  // < 0: relative, |t_initial| times s^2 = tr cov(X) + tr cov(V) (the spread of each set
  // about its own centroid), |t_final| times t_initial. Automatic: t_initial = 0.1 s^2
  // (below the temperature at which, with lambda = 0, the warped targets collapse onto the
  // centroid of X and forget V; docs/REGISTRATION.md), t_final = 1e-4 t_initial.
  float t_initial = 0.0f;
  float t_final = 0.0f;
  float anneal_rate = 0.93f;              // T <- T * anneal_rate per level, clamped to [0.5, 0.995]
  std::uint8_t sinkhorn_iterations = 20;  // row + column normalisations per soft-assign
  std::uint8_t iterations_per_temperature = 1;  // alternations of soft-assign and TPS solve
  // Bending weight lambda of eq. (1), in the normalised frame (X and V centred together and
  // scaled to unit rms radius). 0 is the paper's setting.
  float lambda = 0.0f;
  // Chui & Rangarajan's annealed bending weight: lambda(T) = lambda + lambda_anneal * T/T0.
  // Refactors the TPS system every level. Measured worse here (docs/REGISTRATION.md).
  float lambda_anneal = 0.0f;
  // Weight of an anchor term anchor * sum_j |f(v_j) - v_j|^2 added to eq. (1): it keeps the
  // warp near the identity, so that the soft-assign weighs the agents' real travel. 0 is the
  // paper's setting; 100 gave the optimal assignment in 99.6 % of the quality-test instances.
  float anchor = 0.0f;
  // Ridge added to the TPS system (normalised frame): +regulariser on the kernel diagonal and
  // -regulariser on the affine block, so coincident targets or a collinear V (n <= 3, a pinned
  // pair) still give a nonsingular system. Tiny against the kernel entries (~1).
  float regulariser = 1.0e-4f;
  // Weight of the outlier row and column relative to a perfect match at t_initial (the
  // outlier cost -t_initial * ln(outlier_weight) then stays fixed). 0: no outlier row or
  // column, the default: every agent must get a slot.
  float outlier_weight = 0.0f;
  // Pin source point 0 (the leader) to target 0 (slot 1) and register only the others.
  bool pin_first = true;
};

struct RegistrationResult {
  std::uint8_t n = 0;
  // slot_of[i] = 0-based index of the target point assigned to source point i; a
  // permutation of 0..n-1 for every input.
  std::array<std::uint8_t, kMaxAgents> slot_of{};
  bool converged = false;               // every hardened entry of M was >= 0.5 (M was near-hard)
  std::uint16_t temperatures = 0;       // annealing levels run
  float final_temperature = 0.0f;       // m^2
  float min_assigned_weight = 0.0f;     // smallest m_ij of the hardened assignment
  std::uint16_t non_finite_inputs = 0;  // invalid coordinates (NaN, inf, |c| > 1e7 m) replaced
};

// The parameters the leader's Turn-Back uses: lambda = 0 as the paper says, plus the anchor
// that keeps the warp near the identity (docs/REGISTRATION.md: with lambda = 0 alone the spline
// interpolates any soft correspondence, so nothing ties the slots to where the agents are), a
// faster anneal and 10 Sinkhorn sweeps: near-optimal assignments at about a quarter of the work
// of the defaults. The leader is not among the points (it keeps slot 1): nothing is pinned.
inline RegistrationParams turn_back_params() {
  RegistrationParams p;
  p.anchor = 100.0f;
  p.anneal_rate = 0.85f;
  p.sinkhorn_iterations = 10;
  p.pin_first = false;
  return p;
}

class Registration {
 public:
  static constexpr int kN = static_cast<int>(kMaxAgents);
  static constexpr int kM = kN + 1;  // soft-assign matrix with the outlier row and column
  static constexpr int kS = kN + 3;  // TPS system: n kernel rows + 3 affine rows
  // Work units of one exp or log (our fmath polynomials) against a multiply-add.
  static constexpr std::uint32_t kTranscendentalWork = 6;
  // The pieces, in order (Kernel and Lu only when the bending weight changed), then the
  // hardening passes. cursor_ walks the columns, rows, sides or passes of a stage.
  enum class Stage : std::uint8_t {
    Idle,
    Level,            // next level: refactor the TPS system or go straight to soft-assign
    Kernel,           // TPS system, column cursor_
    Lu,               // its LU factorisation, column cursor_
    Distances,        // soft-assign: reduced squared distances of column cursor_
    RowShift,         // the potential of row cursor_
    ColumnExp,        // column potential and exponentials of column cursor_
    Outliers,         // outlier row and column
    SinkhornRows,     // half-sweep sweep_: row scalings
    SinkhornColumns,  // half-sweep sweep_: column scalings
    Absorb,           // M and the potentials take the scalings
    TpsTargets,       // the TPS update: soft correspondence of target cursor_
    TpsSolve,         // ... the triangular solves of side cursor_ (x, y); ends the iteration
    Harden,           // greedy pass cursor_
    Done,
  };

  // Work units of a piece (a pure function of k, the stage and its cursor: the same count on
  // every target). Each is an estimate of its inner-loop operations, exp and log weighted.
  static constexpr std::uint32_t piece_work(Stage stage, std::uint32_t k, std::uint32_t cursor) {
    const std::uint32_t s = k + 3u;
    constexpr std::uint32_t e = kTranscendentalWork;
    switch (stage) {
      case Stage::Kernel:
        return cursor < k ? k * (e + 2u) + 3u : 3u;
      case Stage::Lu: {
        const std::uint32_t rest = s - cursor - 1u;
        return 3u * s + rest * rest;
      }
      case Stage::Distances:  // the constant: a piece's own cost, measured on the M4F
        return 2u * k + 6u;
      case Stage::RowShift:
        return 2u * k + 8u;
      case Stage::ColumnExp:
        return k * (e + 2u);
      case Stage::Outliers:
        return 2u * k * e + 2u * k;
      case Stage::SinkhornRows:
      case Stage::SinkhornColumns:
        return k * k + 2u * k;
      case Stage::Absorb:
        return k * k + 2u * k * e;
      case Stage::TpsTargets:
        return 3u * k + 4u;
      case Stage::TpsSolve:  // both triangles of one side, then f(v) after the y side
        return s * s + 3u * s + (cursor == 0u ? 0u : 2u * k);
      case Stage::Harden:
        return (k - cursor) * k + k + 8u;  // the free entries, the column checks, the pass
      case Stage::Level:
        return 8u;  // the level's bookkeeping: measured about 90 instructions on the M4F
      case Stage::Idle:
      case Stage::Done:
        break;
    }
    return 1u;
  }
  // The largest indivisible piece of work for k points (a stage's largest piece is its
  // first or, for TpsSolve, its second).
  static constexpr std::uint32_t max_chunk_work(std::uint32_t k) {
    std::uint32_t most = 0;
    for (int st = static_cast<int>(Stage::Level); st < static_cast<int>(Stage::Done); ++st) {
      for (std::uint32_t cursor = 0; cursor < 2u; ++cursor) {
        const std::uint32_t w = piece_work(static_cast<Stage>(st), k, cursor);
        most = w > most ? w : most;
      }
    }
    return most;
  }

  // Starts a registration of n source points (x0, y0, x1, y1, ...) onto n target points.
  // n > kMaxAgents is clamped. Cheap: copies and normalises the points.
  void start(const float* src_xy, const float* dst_xy, std::uint8_t n, const RegistrationParams& p);
  // Runs pieces of work (a column of the TPS factorisation, a Sinkhorn half-sweep, a pass of
  // the hardening, ...) while they fit in `budget` work units, and always at least one when
  // budget > 0; returns true when the registration is done.
  bool run(std::uint32_t budget);
  bool done() const { return stage_ == Stage::Done; }
  const RegistrationResult& result() const { return result_; }
  // Levels the annealing schedule has in total (known after start()).
  std::uint16_t levels() const { return levels_; }
  // Work units done since start(), and by the last run() call.
  std::uint32_t work() const { return work_; }
  std::uint32_t last_run_work() const { return last_run_work_; }

  // The piece the next run() starts with, and its name (the Cortex-M work meter reports per
  // stage).
  Stage stage() const { return stage_; }
  static const char* stage_name(Stage s);

  // start() and run() to completion.
  const RegistrationResult& solve(const float* src_xy, const float* dst_xy, std::uint8_t n,
                                  const RegistrationParams& p);

 private:
  using Points = Eigen::Matrix<float, 2, kN>;
  using Vec = Eigen::Matrix<float, kN, 1>;

  std::uint32_t chunk_work() const;
  void do_chunk();
  void begin_level();
  void end_iteration();
  void kernel_column(int b);
  void lu_column(int col);
  void distances(int j);
  void row_shift(int i);
  void column_exp(int j);
  void outliers();
  void sinkhorn_rows();
  void sinkhorn_columns();
  void absorb();
  void tps_targets(int j);
  void tps_solve(int side);
  void harden_pass();

  RegistrationParams p_{};
  RegistrationResult result_{};
  Stage stage_ = Stage::Idle;
  std::uint16_t cursor_ = 0;
  std::uint8_t sweep_ = 0;      // Sinkhorn sweeps done in this soft-assign
  std::uint8_t iteration_ = 0;  // soft-assign + TPS alternations done at this temperature
  bool solved_ = true;          // the TPS update's solves so far were finite
  std::uint32_t work_ = 0;
  std::uint32_t last_run_work_ = 0;
  std::uint8_t off_ = 0;  // 1 when point 0 is pinned
  std::uint8_t k_ = 0;    // points registered (n - off_)
  std::uint16_t levels_ = 0;
  std::uint16_t level_ = 0;
  float t0_ = 0.0f;  // normalised temperatures
  float t_ = 0.0f;
  float rate_ = 0.93f;
  float scale_ = 1.0f;         // normalised = (metres - centre) * scale
  float outlier_cost_ = 0.0f;  // normalised; < 0: no outliers
  float lambda_ = 0.0f;        // the parameters, sanitised
  float lambda_anneal_ = 0.0f;
  float anchor_ = 0.0f;
  float eps_ = 0.0f;
  float factored_lambda_ = -1.0f;  // bending weight of the factored TPS system
  float level_lambda_ = 0.0f;      // bending weight of the current level
  float min_weight_ = 1.0f;        // hardening: smallest assigned m_ij so far

  Points x_;   // sources, normalised
  Points v_;   // targets, normalised
  Points fv_;  // f(v_j): the warped targets
  Points y_;   // soft correspondences of the targets
  Vec alpha_;  // dual potentials of the rows (sources) and columns (targets)
  Vec beta_;
  Vec r_;  // Sinkhorn scalings
  Vec c_;
  Eigen::Matrix<float, kM, kM> m_;   // kernel, then the soft-assign matrix M
  Eigen::Matrix<float, kS, kS> lu_;  // TPS system, LU-factored in place
  Eigen::Matrix<float, kS, 2> rhs_;
  std::array<std::uint8_t, kS> perm_{};
  std::array<bool, kN> row_used_{};  // hardening: rows and columns assigned so far
  std::array<bool, kN> col_used_{};
};

}  // namespace swarm::fw
