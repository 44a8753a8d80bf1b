#include "ship_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace fdi::ship {

PropellerTable PropellerTable::Default() {
  return PropellerTable({{0.0, 0.0000, -0.300, 0.0040, -0.0100},
                         {0.5, 0.2051, -0.3513, 0.01836, -0.02338},
                         {0.6, 0.2583, -0.3718, 0.02557, -0.02985},
                         {0.7, 0.3129, -0.3893, 0.03449, -0.03653},
                         {0.8, 0.3677, -0.4036, 0.04502, -0.04332},
                         {0.9, 0.4217, -0.4145, 0.05706, -0.05011},
                         {1.0, 0.4740, -0.4220, 0.07049, -0.05681},
                         {1.1, 0.5239, -0.4262, 0.08515, -0.06328},
                         {1.2, 0.5713, -0.4272, 0.10087, -0.06943},
                         {1.3, 0.6161, -0.4255, 0.11745, -0.07516},
                         {1.4, 0.6586, -0.4217, 0.13470, -0.08048}});
}

PropellerTable::PropellerTable(std::vector<Row> rows) : rows_(std::move(rows)) {
  if (rows_.size() < 2) throw std::invalid_argument("the propeller table needs at least two rows");
  if (rows_.front().theta != 0.0) {
    throw std::invalid_argument(
        "the propeller table's first row is theta = 0 (negative pitch "
        "mirrors the positive rows)");
  }
  double smallest = HUGE_VAL;
  for (std::size_t i = 1; i < rows_.size(); ++i) {
    const double step = rows_[i].theta - rows_[i - 1].theta;
    if (!(step > 0.0)) {
      throw std::invalid_argument(
          "the propeller table's theta must increase from row to row (row " +
          std::to_string(i + 1) + ")");
    }
    smallest = std::min(smallest, step);
  }
  // Buckets half the smallest spacing wide: a bucket's start lies in a segment, and a theta in
  // the bucket is at most one segment further.
  const double width = 0.5 * smallest;
  inverse_width_ = 1.0 / width;
  const auto buckets = static_cast<std::size_t>(rows_.back().theta / width) + 2;
  last_bucket_ = static_cast<double>(buckets - 1);
  bucket_.resize(buckets);
  for (std::size_t i = 0; i + 1 < rows_.size(); ++i) {
    const Row& r0 = rows_[i];
    const Row& r1 = rows_[i + 1];
    const double w = r1.theta - r0.theta;
    const double end = i + 2 < rows_.size() ? r1.theta : HUGE_VAL;
    segments_.push_back({r0.theta, r0.a, (r1.a - r0.a) / w, r0.b, (r1.b - r0.b) / w, r0.c,
                         (r1.c - r0.c) / w, r0.d, (r1.d - r0.d) / w, end});
  }
  std::size_t segment = 0;
  for (std::size_t k = 0; k < buckets; ++k) {
    const double theta = static_cast<double>(k) * width;
    while (theta >= segments_[segment].end) ++segment;
    bucket_[k] = static_cast<int>(segment);
  }
}

namespace {
// The table with constant factors folded into each column: value = row * factor.
PropellerTable Scaled(const PropellerTable& table, double a, double b, double c, double d) {
  std::vector<PropellerTable::Row> rows = table.rows();
  for (auto& r : rows) {
    r.a *= a;
    r.b *= b;
    r.c *= c;
    r.d *= d;
  }
  return PropellerTable(std::move(rows));
}
}  // namespace

// The thrust and torque factors a rho D^4, b rho D^3 (1 - w), c rho D^5, d rho D^4 (1 - w) go
// into `forces_`; into `rates_` the same times h / 2 and divided by m / (1 - t) (thrust) or
// 2 pi I_m (torque). The negative-pitch rules are linear, so they hold for the scaled rows too.
Model::Model(const Parameters& p, PropellerTable table, int substeps)
    : p_(p),
      h_(p.controller_period / substeps),
      half_(0.5 * h_),
      sixth_(h_ / 6.0),
      table_(std::move(table)),
      forces_(table_),
      rates_(table_),
      half_q_n_(half_ / (2.0 * std::numbers::pi * p.i_m)),
      half_q_e_(half_ / p.tau_c),
      half_k_r_(half_ * p.k_r / p.mass),
      half_per_mass_(half_ / p.mass) {
  if (substeps < 1) throw std::invalid_argument("substeps must be at least 1");
  const double d3 = p.rho * std::pow(p.diameter, 3);
  const double d4 = d3 * p.diameter;
  const double d5 = d4 * p.diameter;
  const double thrust = d4, thrust_u = d3 * (1.0 - p.wake);
  const double torque = d5, torque_u = d4 * (1.0 - p.wake);
  forces_ = Scaled(table_, thrust, thrust_u, torque, torque_u);
  const double f = (1.0 - p.thrust_deduction) * half_per_mass_;
  rates_ = Scaled(table_, thrust * f, thrust_u * f, torque * half_q_n_, torque_u * half_q_n_);
}

namespace {
// The root of a decreasing function on [lo, hi] by bisection, to double precision.
template <class F>
double Bisect(F f, double lo, double hi) {
  for (int i = 0; i < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(hi)); ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

Model::Steady Model::SteadyState(double theta, double n) const {
  // Thrust balance (1 - t) T(theta, n, U) = k_R U |U|: decreasing in U (b < 0), one root.
  const auto speed = [&](double shaft) {
    return Bisect(
        [&](double u) {
          return (1.0 - p_.thrust_deduction) * Forces(theta, shaft, u).thrust -
                 p_.k_r * u * std::abs(u);
        },
        -100.0, 100.0);
  };
  Steady s;
  s.x.theta = theta;
  s.x.n = n;
  s.x.u = speed(n);
  s.x.q_e = Forces(theta, n, s.x.u).torque;
  s.y = s.x.q_e / p_.k_y;
  if (s.y > 1.0) {
    // Full fuel: the shaft speed where the propeller torque meets the engine's K_y.
    s.x.n = Bisect([&](double shaft) { return p_.k_y - Forces(theta, shaft, speed(shaft)).torque; },
                   0.0, n);
    s.x.u = speed(s.x.n);
    s.x.q_e = p_.k_y;
    s.y = 1.0;
  }
  return s;
}

}  // namespace fdi::ship
