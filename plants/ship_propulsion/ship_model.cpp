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
  // Buckets half the smallest spacing wide: a bucket's start lies in a row's segment, and a theta
  // in the bucket is at most one segment further.
  bucket_width_ = 0.5 * smallest;
  inverse_width_ = 1.0 / bucket_width_;
  const auto buckets = static_cast<std::size_t>(rows_.back().theta / bucket_width_) + 2;
  bucket_.resize(buckets);
  for (std::size_t i = 0; i + 1 < rows_.size(); ++i) {
    const Row& r0 = rows_[i];
    const Row& r1 = rows_[i + 1];
    const double w = r1.theta - r0.theta;
    segments_.push_back({r0.theta, r0.a, (r1.a - r0.a) / w, r0.b, (r1.b - r0.b) / w, r0.c,
                         (r1.c - r0.c) / w, r0.d, (r1.d - r0.d) / w});
  }
  std::size_t row = 0;
  for (std::size_t k = 0; k < buckets; ++k) {
    const double theta = static_cast<double>(k) * bucket_width_;
    while (row + 2 < rows_.size() && theta >= rows_[row + 1].theta) ++row;
    bucket_[k] = static_cast<int>(row);
  }
}

namespace {
// The table with the constant factors of the thrust and torque equations folded in:
// a rho D^4, b rho D^3 (1 - w), c rho D^5, d rho D^4 (1 - w).
PropellerTable Scaled(const PropellerTable& table, const Parameters& p) {
  const double d3 = p.rho * std::pow(p.diameter, 3);
  const double d4 = d3 * p.diameter;
  const double d5 = d4 * p.diameter;
  std::vector<PropellerTable::Row> rows = table.rows();
  for (auto& r : rows) {
    r.a *= d4;
    r.b *= d3 * (1.0 - p.wake);
    r.c *= d5;
    r.d *= d4 * (1.0 - p.wake);
  }
  return PropellerTable(std::move(rows));
}
}  // namespace

Model::Model(const Parameters& p, PropellerTable table)
    : p_(p),
      table_(std::move(table)),
      forces_(Scaled(table_, p)),
      inv_tau_c_(1.0 / p.tau_c),
      inv_2pi_i_m_(1.0 / (2.0 * std::numbers::pi * p.i_m)),
      inv_mass_(1.0 / p.mass),
      thrust_factor_(1.0 - p.thrust_deduction) {}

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
