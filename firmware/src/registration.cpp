#include "firmware/registration.hpp"

#include "firmware/fmath.hpp"

namespace swarm::fw {

namespace {

constexpr float kTiny = 1.0e-30f;         // floor of Sinkhorn sums and LU pivots
constexpr float kMaxCoordinate = 1.0e7f;  // m; beyond (or NaN/inf) a coordinate is invalid
constexpr std::uint16_t kMaxLevels = 2000;

bool valid(float v) {
  return v >= -kMaxCoordinate && v <= kMaxCoordinate;  // false for NaN
}
bool finite(float v) {
  return v == v && v < 3.0e38f && v > -3.0e38f;
}
// A weight parameter: NaN and negative values become 0, absurd ones are capped.
float weight(float v) {
  return v > 0.0f ? fm::min(v, 1.0e6f) : 0.0f;
}

// TPS kernel U(r) = r^2 ln r = q ln(q) / 2 with q = r^2; U(0) = 0.
float tps_kernel(float q) {
  return q > 0.0f ? 0.5f * q * fm::log(q) : 0.0f;
}

}  // namespace

void Registration::start(const float* src_xy, const float* dst_xy, std::uint8_t n,
                         const RegistrationParams& p) {
  if (n > kN) n = static_cast<std::uint8_t>(kN);
  if (src_xy == nullptr || dst_xy == nullptr) n = 0;
  p_ = p;
  result_ = RegistrationResult{};
  result_.n = n;
  off_ = (p.pin_first && n >= 1) ? 1 : 0;
  k_ = static_cast<std::uint8_t>(n - off_);
  level_ = 0;
  levels_ = 0;
  factored_lambda_ = -1.0f;
  cursor_ = 0;
  work_ = 0;
  last_run_work_ = 0;
  for (std::uint8_t i = 0; i < n; ++i) result_.slot_of[i] = i;
  if (k_ <= 1) {
    result_.converged = true;
    result_.min_assigned_weight = 1.0f;
    stage_ = Stage::Done;
    return;
  }

  // Centre and scale over the registered points. Invalid coordinates (NaN, inf, beyond
  // kMaxCoordinate) become the centre of the valid ones: every input gets a defined answer.
  float sum[2] = {0.0f, 0.0f};
  float count[2] = {0.0f, 0.0f};
  for (int i = off_; i < n; ++i) {
    for (int a = 0; a < 2; ++a) {
      const float s = src_xy[2 * i + a];
      const float d = dst_xy[2 * i + a];
      if (valid(s)) {
        sum[a] += s;
        count[a] += 1.0f;
      }
      if (valid(d)) {
        sum[a] += d;
        count[a] += 1.0f;
      }
    }
  }
  float centre[2];
  for (int a = 0; a < 2; ++a) centre[a] = count[a] > 0.0f ? sum[a] / count[a] : 0.0f;
  float ss = 0.0f;
  for (int i = 0; i < k_; ++i) {
    for (int a = 0; a < 2; ++a) {
      float s = src_xy[2 * (i + off_) + a];
      float d = dst_xy[2 * (i + off_) + a];
      if (!valid(s)) {
        s = centre[a];
        ++result_.non_finite_inputs;
      }
      if (!valid(d)) {
        d = centre[a];
        ++result_.non_finite_inputs;
      }
      x_(a, i) = s - centre[a];
      v_(a, i) = d - centre[a];
      ss += x_(a, i) * x_(a, i) + v_(a, i) * v_(a, i);
    }
  }
  const float rms = fm::sqrt(ss / (2.0f * static_cast<float>(k_)));
  scale_ = rms > 1.0e-6f ? 1.0f / rms : 1.0f;
  for (int i = 0; i < k_; ++i) {
    for (int a = 0; a < 2; ++a) {
      x_(a, i) *= scale_;
      v_(a, i) *= scale_;
    }
  }

  // Temperature schedule, normalised (squared distances in units of the rms radius). Its
  // scale is the spread of the two sets about their own centroids, tr cov(X) + tr cov(V): the
  // doubly stochastic M does not see a translation between X and V (it only adds row and
  // column terms to the squared distances), and with lambda = 0 the warped targets collapse
  // onto the centroid of X above a temperature of the order of that spread.
  float mx[2] = {0.0f, 0.0f}, mv[2] = {0.0f, 0.0f};
  for (int i = 0; i < k_; ++i) {
    for (int a = 0; a < 2; ++a) {
      mx[a] += x_(a, i);
      mv[a] += v_(a, i);
    }
  }
  const float inv_k = 1.0f / static_cast<float>(k_);
  for (int a = 0; a < 2; ++a) {
    mx[a] *= inv_k;
    mv[a] *= inv_k;
  }
  float spread = 0.0f;
  for (int i = 0; i < k_; ++i) {
    for (int a = 0; a < 2; ++a) {
      spread += (x_(a, i) - mx[a]) * (x_(a, i) - mx[a]) + (v_(a, i) - mv[a]) * (v_(a, i) - mv[a]);
    }
  }
  spread *= inv_k;
  const float s2 = scale_ * scale_;
  if (p.t_initial > 0.0f) {
    t0_ = p.t_initial * s2;
  } else if (p.t_initial < 0.0f) {
    t0_ = -p.t_initial * spread;
  } else {
    t0_ = 0.1f * spread;
  }
  if (!(t0_ > 1.0e-12f && t0_ < 1.0e12f)) t0_ = 0.1f;
  float tf = t0_ * 1.0e-4f;
  if (p.t_final > 0.0f) {
    tf = p.t_final * s2;
  } else if (p.t_final < 0.0f) {
    tf = -p.t_final * t0_;
  }
  if (!(tf > 0.0f) || tf > t0_) tf = t0_;
  rate_ = p.anneal_rate == p.anneal_rate ? fm::clamp(p.anneal_rate, 0.5f, 0.995f) : 0.93f;
  levels_ = 1;
  for (float t = t0_ * rate_; t >= tf && levels_ < kMaxLevels; t *= rate_) ++levels_;
  t_ = t0_;
  const float w = p.outlier_weight;
  outlier_cost_ = w > 0.0f ? (w < 1.0f ? -t0_ * fm::log(w) : 0.0f) : -1.0f;

  lambda_ = weight(p.lambda);
  lambda_anneal_ = weight(p.lambda_anneal);
  anchor_ = weight(p.anchor);
  eps_ = fm::min(weight(p.regulariser), 1.0f);
  fv_ = v_;
  alpha_.setZero();
  beta_.setZero();
  stage_ = Stage::Level;
}

bool Registration::run(std::uint32_t budget) {
  last_run_work_ = 0;
  bool first = true;
  while (stage_ != Stage::Idle && stage_ != Stage::Done && budget > 0) {
    const std::uint32_t w = chunk_work();
    if (!first && w > budget) break;  // the first piece always runs: any budget progresses
    do_chunk();
    budget = w >= budget ? 0 : budget - w;
    last_run_work_ += w;
    first = false;
  }
  work_ += last_run_work_;
  return done();
}

const RegistrationResult& Registration::solve(const float* src_xy, const float* dst_xy,
                                              std::uint8_t n, const RegistrationParams& p) {
  start(src_xy, dst_xy, n, p);
  while (!run(0xFFFFFFFFu)) {
  }
  return result_;
}

std::uint32_t Registration::chunk_work() const {
  return piece_work(stage_, k_, cursor_);
}

const char* Registration::stage_name(Stage s) {
  switch (s) {
    case Stage::Idle:
      return "idle";
    case Stage::Level:
      return "level";
    case Stage::Kernel:
      return "kernel";
    case Stage::Lu:
      return "lu";
    case Stage::Distances:
      return "distances";
    case Stage::RowShift:
      return "row_shift";
    case Stage::ColumnExp:
      return "column_exp";
    case Stage::Outliers:
      return "outliers";
    case Stage::SinkhornRows:
      return "sinkhorn_rows";
    case Stage::SinkhornColumns:
      return "sinkhorn_columns";
    case Stage::Absorb:
      return "absorb";
    case Stage::TpsTargets:
      return "tps_targets";
    case Stage::TpsSolve:
      return "tps_solve";
    case Stage::Harden:
      return "harden";
    case Stage::Done:
      break;
  }
  return "done";
}

void Registration::do_chunk() {
  switch (stage_) {
    case Stage::Level:
      begin_level();
      return;
    case Stage::Kernel:
      kernel_column(cursor_);
      if (++cursor_ >= k_ + 3) {
        cursor_ = 0;
        stage_ = Stage::Lu;
      }
      return;
    case Stage::Lu:
      lu_column(cursor_);
      if (++cursor_ >= k_ + 3) {
        cursor_ = 0;
        stage_ = Stage::Distances;
      }
      return;
    case Stage::Distances:
      distances(cursor_);
      if (++cursor_ >= k_) {
        cursor_ = 0;
        stage_ = Stage::RowShift;
      }
      return;
    case Stage::RowShift:
      row_shift(cursor_);
      if (++cursor_ >= k_) {
        cursor_ = 0;
        stage_ = Stage::ColumnExp;
      }
      return;
    case Stage::ColumnExp:
      column_exp(cursor_);
      if (++cursor_ >= k_) {
        cursor_ = 0;
        stage_ = Stage::Outliers;
      }
      return;
    case Stage::Outliers:
      outliers();
      sweep_ = 0;
      stage_ = Stage::SinkhornRows;
      return;
    case Stage::SinkhornRows:
      sinkhorn_rows();
      stage_ = Stage::SinkhornColumns;
      return;
    case Stage::SinkhornColumns: {
      sinkhorn_columns();
      const int sweeps = p_.sinkhorn_iterations > 0 ? p_.sinkhorn_iterations : 1;
      stage_ = ++sweep_ < sweeps ? Stage::SinkhornRows : Stage::Absorb;
      return;
    }
    case Stage::Absorb:
      absorb();
      cursor_ = 0;
      stage_ = Stage::TpsTargets;
      return;
    case Stage::TpsTargets:
      tps_targets(cursor_);
      if (++cursor_ >= k_) {
        cursor_ = 0;
        stage_ = Stage::TpsSolve;
      }
      return;
    case Stage::TpsSolve:
      tps_solve(cursor_);
      if (++cursor_ >= 2) {
        cursor_ = 0;
        end_iteration();
      }
      return;
    case Stage::Harden:
      harden_pass();
      if (++cursor_ >= k_) {
        result_.min_assigned_weight = min_weight_;
        result_.converged = min_weight_ >= 0.5f;
        stage_ = Stage::Done;
      }
      return;
    case Stage::Idle:
    case Stage::Done:
      return;
  }
}

// A temperature level: the TPS system is refactored when its bending weight changed (the
// first level; every level with lambda_anneal), then soft-assign and TPS update alternate
// iterations_per_temperature times. With the anchor, eq. (1) + anchor * sum |f(v_j) - v_j|^2
// equals (1 + anchor) times the TPS fit to (y_j + anchor v_j) / (1 + anchor) with bending
// weight lambda / (1 + anchor).
void Registration::begin_level() {
  level_lambda_ = (lambda_ + lambda_anneal_ * (t_ / t0_)) / (1.0f + anchor_);
  iteration_ = 0;
  cursor_ = 0;
  if (level_lambda_ != factored_lambda_) {
    factored_lambda_ = level_lambda_;
    stage_ = Stage::Kernel;
  } else {
    stage_ = Stage::Distances;
  }
}

void Registration::end_iteration() {
  const int iters = p_.iterations_per_temperature > 0 ? p_.iterations_per_temperature : 1;
  if (++iteration_ < iters) {
    cursor_ = 0;
    stage_ = Stage::Distances;
    return;
  }
  ++result_.temperatures;
  result_.final_temperature = t_ / (scale_ * scale_);
  t_ *= rate_;
  ++level_;
  if (level_ < levels_) {
    stage_ = Stage::Level;
    return;
  }
  row_used_.fill(false);
  col_used_.fill(false);
  min_weight_ = 1.0f;
  cursor_ = 0;
  stage_ = Stage::Harden;
}

// The soft-assign, in pieces: m_ <- M, the soft-assign matrix at temperature t_ for the
// current warp fv_: the kernel exp(-(d_ij - alpha_i - beta_j)/t), d_ij = |x_i - f(v_j)|^2,
// scaled by Sinkhorn to unit row and column sums (the outlier row and column are not
// normalised themselves), the scalings then absorbed into the potentials alpha, beta. Before
// exponentiating, the potentials are shifted so that every row and every column has a reduced
// cost of exactly 0 (an entry of 1): a diagonal scaling, which leaves Sinkhorn's answer
// unchanged but keeps every row and column clear of underflow at any temperature.
//
// Raw column-major access (column j of M starts at m + j * kM): the same arithmetic as
// m_(i, j), without Eigen's per-element call and assertion in debug and sanitizer builds.
void Registration::distances(int j) {
  const int k = k_;
  float* const col = m_.data() + j * kM;
  const float* const x = x_.data();  // x_i = (x[2i], x[2i+1])
  const float fx = fv_.data()[2 * j], fy = fv_.data()[2 * j + 1];
  const float* const alpha = alpha_.data();
  const float bj = beta_[j];
  for (int i = 0; i < k; ++i) {
    const float dx = x[2 * i] - fx;
    const float dy = x[2 * i + 1] - fy;
    col[i] = (dx * dx + dy * dy) - alpha[i] - bj;
  }
}

void Registration::row_shift(int i) {
  const int k = k_;
  float* const m = m_.data();
  float lo = m[i];
  for (int j = 1; j < k; ++j) lo = fm::min(lo, m[j * kM + i]);
  if (!finite(lo)) lo = 0.0f;
  alpha_[i] += lo;
  for (int j = 0; j < k; ++j) m[j * kM + i] -= lo;
}

void Registration::column_exp(int j) {
  const int k = k_;
  float* const col = m_.data() + j * kM;
  const float inv_t = 1.0f / t_;
  float lo = col[0];
  for (int i = 1; i < k; ++i) lo = fm::min(lo, col[i]);
  if (!finite(lo)) lo = 0.0f;
  beta_[j] += lo;
  for (int i = 0; i < k; ++i) col[i] = fm::exp(-(col[i] - lo) * inv_t);
}

// Outlier column k (entries m[k * kM + i]) and outlier row k (entries m[j * kM + k]).
void Registration::outliers() {
  const int k = k_;
  float* const m = m_.data();
  const float inv_t = 1.0f / t_;
  const bool on = outlier_cost_ >= 0.0f;
  for (int i = 0; i < k; ++i) {
    m[k * kM + i] =
        on ? fm::exp(fm::clamp((alpha_[i] - outlier_cost_) * inv_t, -100.0f, 60.0f)) : 0.0f;
    m[i * kM + k] =
        on ? fm::exp(fm::clamp((beta_[i] - outlier_cost_) * inv_t, -100.0f, 60.0f)) : 0.0f;
  }
  m[k * kM + k] = 0.0f;
  for (int j = 0; j < k; ++j) c_[j] = 1.0f;
}

// Row sums column by column (each row's terms still added in the order j = 0, 1, ...).
void Registration::sinkhorn_rows() {
  const int k = k_;
  const float* const m = m_.data();
  float* const r = r_.data();
  for (int i = 0; i < k; ++i) r[i] = m[k * kM + i];
  for (int j = 0; j < k; ++j) {
    const float* const col = m + j * kM;
    const float cj = c_[j];
    for (int i = 0; i < k; ++i) r[i] += col[i] * cj;
  }
  for (int i = 0; i < k; ++i) r[i] = 1.0f / (r[i] > kTiny ? r[i] : kTiny);
}

void Registration::sinkhorn_columns() {
  const int k = k_;
  const float* const m = m_.data();
  const float* const r = r_.data();
  for (int j = 0; j < k; ++j) {
    const float* const col = m + j * kM;
    float sum = col[k];
    for (int i = 0; i < k; ++i) sum += r[i] * col[i];
    c_[j] = 1.0f / (sum > kTiny ? sum : kTiny);
  }
}

void Registration::absorb() {
  const int k = k_;
  const float t = t_;
  float* const m = m_.data();
  const float* const r = r_.data();
  const float* const c = c_.data();
  float* const alpha = alpha_.data();
  float* const beta = beta_.data();
  for (int j = 0; j < k; ++j) {
    float* const col = m + j * kM;
    for (int i = 0; i < k; ++i) col[i] *= r[i] * c[j];
    col[k] *= c[j];
    beta[j] += t * fm::log(c[j]);
  }
  for (int i = 0; i < k; ++i) {
    m[k * kM + i] *= r[i];
    alpha[i] += t * fm::log(r[i]);
  }
}

// The TPS of eq. (1) through the soft correspondences y_j = sum_i m_ij x_i / sum_i m_ij
// (pulled towards v_j by the anchor): the system [K + lambda I, P; P^T, 0] [w; a] = [y; 0]
// (with the ridge of kernel_column()), then f(v_j) = y_j - lambda w_j, its first n rows: for
// lambda = 0 the interpolation f(v_j) = y_j. In pieces: one target's correspondence, then the
// solves of the x side and of the y side (the operations of one pass, in the same order).
void Registration::tps_targets(int j) {
  const int k = k_;
  const float* const col = m_.data() + j * kM;
  const float* const x = x_.data();
  const float* const v = v_.data();
  const float* const fv = fv_.data();
  float* const y = y_.data();
  float* const rx = rhs_.data();  // right-hand sides: x in rx[0..kS), y in rx[kS..2kS)
  float* const ry = rx + kS;
  float mass = 0.0f, sx = 0.0f, sy = 0.0f;
  for (int i = 0; i < k; ++i) {
    mass += col[i];
    sx += col[i] * x[2 * i];
    sy += col[i] * x[2 * i + 1];
  }
  float yx = fv[2 * j], yy = fv[2 * j + 1];
  if (mass > kTiny) {
    yx = sx / mass;
    yy = sy / mass;
  }
  if (anchor_ > 0.0f) {
    const float mix = 1.0f / (1.0f + anchor_);
    yx = (yx + anchor_ * v[2 * j]) * mix;
    yy = (yy + anchor_ * v[2 * j + 1]) * mix;
  }
  y[2 * j] = yx;
  y[2 * j + 1] = yy;
  rx[j] = yx;
  ry[j] = yy;
}

// Side 0 (x) first takes the affine rows' zeros and the row swaps of both sides; side 1 (y)
// ends with the warp.
void Registration::tps_solve(int side) {
  const int k = k_;
  const int s = k + 3;
  const float* const lu = lu_.data();  // column-major, leading dimension kS
  float* const rx = rhs_.data();
  float* const ry = rx + kS;
  if (side == 0) {
    for (int a = k; a < s; ++a) rx[a] = ry[a] = 0.0f;
    // Row swaps, forward substitution (unit lower factor), back substitution (upper).
    for (int a = 0; a < s; ++a) {
      const int pa = perm_[static_cast<std::size_t>(a)];
      if (pa == a) continue;
      float tmp = rx[a];
      rx[a] = rx[pa];
      rx[pa] = tmp;
      tmp = ry[a];
      ry[a] = ry[pa];
      ry[pa] = tmp;
    }
    solved_ = true;
  }
  float* const rc = side == 0 ? rx : ry;
  for (int a = 1; a < s; ++a) {
    float acc = rc[a];
    for (int q = 0; q < a; ++q) acc -= lu[q * kS + a] * rc[q];
    rc[a] = acc;
  }
  bool ok = solved_;
  for (int a = s - 1; a >= 0; --a) {
    float acc = rc[a];
    for (int q = a + 1; q < s; ++q) acc -= lu[q * kS + a] * rc[q];
    rc[a] = acc / lu[a * kS + a];
    ok = ok && finite(rc[a]);
  }
  solved_ = ok;
  if (side == 0) return;
  // A non-finite solution (it should not happen with the ridge) falls back to interpolation.
  const float lam = level_lambda_ + eps_;
  const float* const y = y_.data();
  float* const fv = fv_.data();
  for (int j = 0; j < k; ++j) {
    fv[2 * j] = y[2 * j] - (ok ? lam * rx[j] : 0.0f);
    fv[2 * j + 1] = y[2 * j + 1] - (ok ? lam * ry[j] : 0.0f);
  }
}

// lu_ <- the TPS system [K + (lambda + eps) I, P; P^T, -eps I], P = [1 v], eps = the
// regulariser, column b (b >= k: the affine columns, whose P^T rows the kernel columns wrote):
// with eps > 0 it is nonsingular even for coincident targets (two equal kernel rows) or a
// collinear V (P of rank 2), and otherwise moves f by O(eps).
void Registration::kernel_column(int b) {
  const int k = k_;
  const int s = k + 3;
  float* const lu = lu_.data();  // element (a, b) at lu[b * kS + a]
  float* const col = lu + b * kS;
  if (b >= k) {
    for (int a = k; a < s; ++a) col[a] = a == b ? -eps_ : 0.0f;
    return;
  }
  const float* const v = v_.data();
  for (int a = 0; a < k; ++a) {
    const float dx = v[2 * a] - v[2 * b];
    const float dy = v[2 * a + 1] - v[2 * b + 1];
    col[a] = tps_kernel(dx * dx + dy * dy);
  }
  col[b] += level_lambda_ + eps_;
  col[k] = 1.0f;
  col[k + 1] = v[2 * b];
  col[k + 2] = v[2 * b + 1];
  lu[k * kS + b] = 1.0f;
  lu[(k + 1) * kS + b] = v[2 * b];
  lu[(k + 2) * kS + b] = v[2 * b + 1];
}

// One column of the in-place LU factorisation with partial pivoting (row swaps in perm_):
// the pivot, the multipliers, and the update of the trailing columns.
void Registration::lu_column(int col) {
  const int s = k_ + 3;
  float* const lu = lu_.data();
  float* const pc = lu + col * kS;
  int piv = col;
  float best = fm::abs(pc[col]);
  for (int a = col + 1; a < s; ++a) {
    if (fm::abs(pc[a]) > best) {
      best = fm::abs(pc[a]);
      piv = a;
    }
  }
  perm_[static_cast<std::size_t>(col)] = static_cast<std::uint8_t>(piv);
  for (int b = 0; b < s && piv != col; ++b) {
    const float tmp = lu[b * kS + col];
    lu[b * kS + col] = lu[b * kS + piv];
    lu[b * kS + piv] = tmp;
  }
  if (!(fm::abs(pc[col]) > kTiny)) pc[col] = kTiny;
  const float inv = 1.0f / pc[col];
  for (int a = col + 1; a < s; ++a) pc[a] *= inv;  // the multipliers l_a
  for (int b = col + 1; b < s; ++b) {
    float* const pb = lu + b * kS;
    const float u = pb[col];
    if (u == 0.0f) continue;
    for (int a = col + 1; a < s; ++a) pb[a] -= pc[a] * u;
  }
}

// M -> a permutation, one pass per assigned pair: the largest remaining m_ij whose row and
// column are both still free (ties: the lowest j, then the lowest i). A valid permutation for
// every M, NaN entries included (they never win a comparison).
void Registration::harden_pass() {
  const int k = k_;
  const float* const m = m_.data();
  int bi = -1, bj = -1;
  float best = 0.0f;
  for (int j = 0; j < k; ++j) {
    if (col_used_[static_cast<std::size_t>(j)]) continue;
    const float* const col = m + j * kM;
    for (int i = 0; i < k; ++i) {
      if (row_used_[static_cast<std::size_t>(i)]) continue;
      const float w = col[i];
      if (bi < 0 || w > best) {
        best = w == w ? w : 0.0f;
        bi = i;
        bj = j;
      }
    }
  }
  row_used_[static_cast<std::size_t>(bi)] = true;
  col_used_[static_cast<std::size_t>(bj)] = true;
  result_.slot_of[static_cast<std::size_t>(bi + off_)] = static_cast<std::uint8_t>(bj + off_);
  min_weight_ = fm::min(min_weight_, best);
}

}  // namespace swarm::fw
