#include "adaptation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fdi/error.hpp"
#include "fdi/events.hpp"

namespace fdi::chain {

const ParamSchema& AdaptSchema() {
  static const ParamSchema schema = [] {
    ParamSchema s;
    s.Required("models", ParamType::kList, "",
               "The [model.NAME] sections to adapt (trainable models with a network view)");
    s.Add("interval", 600.0, "s",
          "Fault-free time gathered before each update: at its end, a mean error off zero "
          "updates the model")
        .Min(1e-9);
    s.Add("hold_off", 300.0, "s",
          "After any alarm, nothing is gathered for this long (the samples still waiting out "
          "the quarantine are dropped at the alarm)")
        .Min(0);
    s.Add("quarantine", 120.0, "s",
          "Each sample waits this long before it is gathered; an alarm drops the samples still "
          "waiting (they may hold the first samples of a fault), and the interval under way keeps "
          "what it gathered before them")
        .Min(0);
    s.Add("damping", 0.1, "1",
          "Levenberg-Marquardt damping of each update: the weight of its mean square change of "
          "the output over the training data against the mean square error per sample")
        .Min(1e-12);
    s.Add("max_change", 0.5, "1",
          "Bound on each update's RMS change of the output over the training data, in RMS "
          "errors of the model on the reference intervals; a larger update is scaled down to it")
        .Min(1e-12);
    s.Add("tolerance", 0.05, "1",
          "An update is rejected when it raises the mean square error on the reference "
          "intervals by more than this share")
        .Min(0);
    s.Add("dead_zone", 2.0, "1",
          "No update while the interval's mean error stays within this many times its healthy "
          "spread (the RMS of the trained model's mean error over intervals of its training "
          "data)")
        .Min(0);
    s.Add("rehearse", 1.0, "1",
          "Weight of the reference intervals' samples in each update's fit, against 1 for the "
          "new interval's (0: fit the new interval alone)")
        .Min(0)
        .Max(1);
    s.Add("reference", 6, "", "Accepted intervals retained as the reference set").Min(1).Max(1000);
    s.Add("update", "gain", "",
          "What an update may change: gain (each output's gain and offset: a change in "
          "proportion to the output, carried over the whole envelope) or layer (every weight of "
          "the output layer: free where the data are, held elsewhere)")
        .Choices({"gain", "layer"});
    s.Add("modes", 2, "",
          "update = gain: also let the output move along this many leading modes of the last "
          "hidden layer over the training data (a change that differs between operating points)")
        .Min(0)
        .Max(100);
    s.Add("curvature", ParamType::kList, "", "",
          "update = gain: models (of `models`) whose outputs may also move in proportion to their "
          "square (the least-squares fit of the trained output's square by the last hidden layer "
          "over the training data): for a relation whose change grows with the square of its "
          "output, as a hull's resistance does with speed");
    s.Add("trend", 10800.0, "s",
          "Time over which the rate of the updates is smoothed; each update then leads the fit by "
          "that rate times the fit's lag (the age of the centre of its data, plus half an "
          "interval), so that a steady drift is met where it is now, not where it was (0: no lead)")
        .Min(0);
    s.Add("guards", true, "",
          "Pause at alarms and for the hold-off, bound each update, reject one that worsens the "
          "reference (false: adapt on everything, to show what the guards buy)");
    return s;
  }();
  return schema;
}

void LeastSquaresSums::Reset(Eigen::Index features, Eigen::Index outputs) {
  a = Eigen::MatrixXd::Zero(features, features);
  b = Eigen::MatrixXd::Zero(features, outputs);
  c = Eigen::VectorXd::Zero(outputs);
  n = 0;
  weighted_n = 0.0;
}

void LeastSquaresSums::Scale(double weight) {
  a *= weight;
  b *= weight;
  c *= weight;
  weighted_n *= weight;
}

void LeastSquaresSums::Add(const LeastSquaresSums& other) {
  weighted_n += other.weighted_n;
  a += other.a;
  b += other.b;
  c += other.c;
  n += other.n;
}

Eigen::VectorXd LeastSquaresSums::Mse(const Eigen::MatrixXd& w) const {
  // sum (w_j phi - t_j)^2 = w_j A w_j' - 2 w_j b_j + c_j.
  Eigen::VectorXd mse(w.rows());
  for (Eigen::Index j = 0; j < w.rows(); ++j) {
    const Eigen::VectorXd wj = w.row(j).transpose();
    const double sum = wj.dot(a * wj) - 2.0 * wj.dot(b.col(j)) + c[j];
    mse[j] = std::max(0.0, sum) / static_cast<double>(std::max<std::int64_t>(n, 1));
  }
  return mse;
}

Eigen::VectorXd LeastSquaresSums::MeanError(const Eigen::MatrixXd& w) const {
  // phi's last entry is 1, so A's last row holds sum phi and b's last row sum t.
  const Eigen::Index last = a.rows() - 1;
  const Eigen::VectorXd sum_phi = a.row(last).transpose();
  Eigen::VectorXd mean(w.rows());
  for (Eigen::Index j = 0; j < w.rows(); ++j) {
    mean[j] =
        (w.row(j).dot(sum_phi) - b(last, j)) / static_cast<double>(std::max<std::int64_t>(n, 1));
  }
  return mean;
}

namespace {

std::string Format(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

const Model& ModelOf(const Slot& slot) {
  return static_cast<const Model&>(*slot.stage);
}

// The largest RMS change over the envelope of an output whose weights move by a row of `step`,
// in that output's `unit`.
double EnvelopeChange(const Eigen::MatrixXd& envelope, const Eigen::MatrixXd& step,
                      const Eigen::VectorXd& unit) {
  double change = 0.0;
  for (Eigen::Index j = 0; j < step.rows(); ++j) {
    const Eigen::VectorXd d = step.row(j).transpose();
    change = std::max(change, std::sqrt(std::max(0.0, d.dot(envelope * d))) / unit[j]);
  }
  return change;
}

}  // namespace

Adaptation::Adaptation(const Config& config, const std::vector<Slot>& slots, const Wiring& wiring,
                       double sample_period, std::vector<Params>& resolved) {
  const auto sections = config.SectionsWithPrefix("adapt");
  settings_.reserve(sections.size());  // models_ point into it
  for (const auto& section : sections) {
    const Params p = Resolve(config, section, AdaptSchema(), "", {});
    resolved.push_back(p);
    AdaptSettings s;
    s.section = section;
    s.models = p.GetList("models");
    const auto samples = [&](const char* key) {
      return static_cast<std::int64_t>(std::llround(p.GetDouble(key) / sample_period));
    };
    s.interval = samples("interval");
    s.hold_off = samples("hold_off");
    s.quarantine = samples("quarantine");
    s.damping = p.GetDouble("damping");
    s.max_change = p.GetDouble("max_change");
    s.tolerance = p.GetDouble("tolerance");
    s.dead_zone = p.GetDouble("dead_zone");
    s.reference = static_cast<std::size_t>(p.GetInt("reference"));
    s.rehearse = p.GetDouble("rehearse");
    s.guards = p.GetBool("guards");
    s.gain_only = p.GetString("update") == "gain";
    s.modes = static_cast<Eigen::Index>(p.GetInt("modes"));
    s.curvature = p.GetList("curvature");
    const double trend = p.GetDouble("trend");
    s.trend = trend > 0 ? std::min(1.0, p.GetDouble("interval") / trend) : 0.0;
    if (s.models.empty()) {
      throw ConfigError(config.Origin(section) + ": [" + section +
                        "] models is empty: name the [model.NAME] sections to adapt.");
    }
    for (const std::string& name : s.curvature) {
      if (std::find(s.models.begin(), s.models.end(), name) == s.models.end()) {
        throw ConfigError(config.Origin(section) + ": [" + section + "] curvature names '" + name +
                          "', which is not one of its models.");
      }
    }
    if (s.interval < 10) {
      throw ConfigError(config.Origin(section) + ": [" + section +
                        "] interval = " + parse::Format(p.GetDouble("interval")) + " s is " +
                        std::to_string(s.interval) + " samples of " + parse::Format(sample_period) +
                        " s; an update needs at least 10.");
    }
    settings_.push_back(std::move(s));
  }
  for (const AdaptSettings& s : settings_) {
    for (const std::string& name : s.models) {
      const std::string where =
          config.Origin(s.section) + ": [" + s.section + "] models names '" + name + "'";
      const auto it = std::find_if(slots.begin(), slots.end(),
                                   [&](const Slot& slot) { return slot.stage->section() == name; });
      if (it == slots.end() || it->stage->role() != Role::kModel) {
        throw ConfigError(where + ", which is not a [model.NAME] section of this chain.");
      }
      for (const Adapted& other : models_) {
        if (slots[other.slot].stage->section() == name) {
          throw ConfigError(where + ", which [" + other.settings->section +
                            "] adapts already: a model adapts in one section.");
        }
      }
      const Model& model = ModelOf(*it);
      if (!model.trainable()) {
        throw ConfigError(where + ", " + model.who() + ", which is not trainable.");
      }
      Adapted a;
      a.settings = &s;
      a.model = name;
      a.slot = static_cast<std::size_t>(it - slots.begin());
      for (const std::string& target : model.targets()) {
        const int channel = wiring.channels.Find(target);
        FDI_DEMAND(channel >= 0, "a model's targets are channels of the chain");
        a.targets.push_back(channel);
      }
      for (std::size_t c = 0; c < slots.size(); ++c) {
        const auto& links = slots[c].stage->network_links();
        if (std::find(links.begin(), links.end(), name) != links.end()) a.consumers.push_back(c);
      }
      models_.push_back(std::move(a));
    }
  }
}

void Adaptation::Prepare(std::vector<Slot>& slots, const TrainingData& data) {
  for (Adapted& a : models_) {
    auto& model = static_cast<Model&>(*slots[a.slot].stage);
    if (!model.adaptable()) {
      throw ConfigError("[" + a.settings->section + "] adapts " + model.who() +
                        ", whose plugin does not let its last layer be updated.");
    }
    const NetworkView& view = *model.network_view();
    const DenseLayer& last = view.layers.back();
    if (last.activation != Activation::kIdentity) {
      throw ConfigError("[" + a.settings->section + "] adapts " + model.who() +
                        ", whose network ends in a " + ActivationName(last.activation) +
                        " layer: adaptation needs a linear output layer.");
    }
    const Eigen::Index m = last.weights.rows(), features = last.weights.cols() + 1;
    a.trained.resize(m, features);
    a.trained << last.weights, last.bias;
    a.weights = a.level = a.trained;
    a.rate = Eigen::MatrixXd::Zero(m, features);
    a.offset = view.output_offset;
    a.scale = view.output_scale;
    a.phi = Eigen::VectorXd::Zero(features);
    a.t = Eigen::VectorXd::Zero(m);
    a.ring = Eigen::MatrixXd::Zero(std::max<std::int64_t>(a.settings->quarantine, 1), features + m);
    a.sample = Eigen::RowVectorXd::Zero(features + m);
    // The envelope, the mean of phi phi' over the model's training rows (held-out rows
    // included), with a little of the identity so that a direction no row excites is still
    // held; and the healthy spread of an interval's mean error, the RMS of the trained model's
    // mean error over consecutive blocks of `interval` rows of the same data.
    if (!data.has_data()) {
      throw ConfigError("[" + a.settings->section + "] adapts " + model.who() +
                        ", and measures each update against the model's training data: the "
                        "chain needs its [train] section and data.");
    }
    const TrainingSet set = data.Assemble(model);
    a.envelope = Eigen::MatrixXd::Zero(features, features);
    std::vector<double> y(static_cast<std::size_t>(m));
    Eigen::MatrixXd square = Eigen::MatrixXd::Zero(features, m);  // sum of phi times y_j^2
    Eigen::VectorXd block = Eigen::VectorXd::Zero(m), spread = Eigen::VectorXd::Zero(m);
    std::int64_t rows = 0, in_block = 0, blocks = 0;
    for (const auto& [x, targets] : {std::pair{&set.inputs, &set.targets},
                                     std::pair{&set.validation_inputs, &set.validation_targets}}) {
      for (Eigen::Index r = 0; r < x->rows(); ++r) {
        const Eigen::VectorXd in = x->row(r).transpose();
        const std::span<const double> span(in.data(), static_cast<std::size_t>(in.size()));
        model.Predict(span, y);
        model.OutputLayerInputs(
            span, std::span<double>(a.phi.data(), static_cast<std::size_t>(features - 1)));
        a.phi[features - 1] = 1.0;
        a.envelope.selfadjointView<Eigen::Lower>().rankUpdate(a.phi);
        for (Eigen::Index j = 0; j < m; ++j) {
          const double out = a.trained.row(j).dot(a.phi);
          square.col(j) += out * out * a.phi;
        }
        ++rows;
        for (Eigen::Index j = 0; j < m; ++j) {
          block[j] += a.trained.row(j).dot(a.phi) - ((*targets)(r, j) - a.offset[j]) / a.scale[j];
        }
        if (++in_block == a.settings->interval) {
          spread += (block / static_cast<double>(in_block)).cwiseAbs2();
          block.setZero();
          in_block = 0;
          ++blocks;
        }
      }
    }
    if (blocks < 2) {
      throw ConfigError(
          "[" + a.settings->section + "] interval = " + std::to_string(a.settings->interval) +
          " samples: the training data of " + model.who() + " hold " + std::to_string(rows) +
          " rows, fewer than two intervals, so the healthy spread of an interval's "
          "mean error cannot be measured; shorten the interval or add data.");
    }
    a.envelope.triangularView<Eigen::StrictlyUpper>() = a.envelope.transpose();
    a.envelope /= static_cast<double>(rows);
    a.envelope.diagonal().array() += 1e-6 * a.envelope.diagonal().mean();
    a.healthy = (spread / static_cast<double>(blocks)).cwiseSqrt().cwiseMax(1e-12);
    // The leading modes of phi over the training rows: eigenvectors of its covariance.
    const Eigen::VectorXd centre = a.envelope.row(features - 1).transpose();
    const Eigen::MatrixXd covariance = a.envelope - centre * centre.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
    const Eigen::Index k = std::min<Eigen::Index>(a.settings->modes, features - 1);
    a.modes = eigen.eigenvectors().rightCols(k);
    const auto& curved = a.settings->curvature;
    if (std::find(curved.begin(), curved.end(), a.model) != curved.end()) {
      a.curvature = a.envelope.ldlt().solve(square / static_cast<double>(rows));
    }
  }
}

void Adaptation::Apply(Adapted& a, const Eigen::MatrixXd& weights, std::vector<Slot>& slots) {
  auto& model = static_cast<Model&>(*slots[a.slot].stage);
  const Eigen::Index p = weights.cols() - 1;
  model.SetOutputLayer(weights.leftCols(p), weights.col(p));
  for (const std::size_t c : a.consumers) {
    slots[c].stage->BindNetwork(model.section(), *model.network_view());
  }
  a.weights = weights;
}

void Adaptation::Reset(std::vector<Slot>& slots) {
  for (Adapted& a : models_) {
    if (a.weights != a.trained) Apply(a, a.trained, slots);
    a.level = a.trained;
    a.rate = Eigen::MatrixXd::Zero(a.trained.rows(), a.trained.cols());
    a.interval.Reset(a.trained.cols(), a.trained.rows());
    a.reference.clear();
    a.hold_until = 0;
    a.waiting = a.first = 0;
    a.accepted = a.bounded = a.rejected = a.idle = a.trend_moves = 0;
  }
}

void Adaptation::Observe(std::int64_t k, double t, const Wiring& wiring, std::vector<Slot>& slots,
                         bool alarm, bool blind, EventWriter* events) {
  for (Adapted& a : models_) {
    const AdaptSettings& s = *a.settings;
    if (s.guards && alarm) {
      // The samples still waiting may hold the fault's first samples: drop them, and wait.
      a.waiting = 0;
      a.hold_until = k + 1 + s.hold_off;
      continue;
    }
    if (k < a.hold_until || blind) continue;
    const Slot& slot = slots[a.slot];
    const Eigen::Index p = a.phi.size() - 1, m = a.t.size();
    ModelOf(slot).OutputLayerInputs(slot.in,
                                    std::span<double>(a.phi.data(), static_cast<std::size_t>(p)));
    a.phi[p] = 1.0;
    for (Eigen::Index j = 0; j < m; ++j) {
      a.t[j] = (wiring.bus[static_cast<std::size_t>(a.targets[static_cast<std::size_t>(j)])] -
                a.offset[j]) /
               a.scale[j];
    }
    if (s.guards && s.quarantine > 0) {
      // The ring of waiting samples, oldest at `first`: once full, its oldest sample is gathered
      // and the new one takes its place.
      const Eigen::Index capacity = a.ring.rows();
      if (a.waiting < capacity) {
        a.ring.row((a.first + a.waiting) % capacity) << a.phi.transpose(), a.t.transpose();
        ++a.waiting;
        continue;
      }
      a.ring.row(a.first).swap(a.sample);
      a.ring.row(a.first) << a.phi.transpose(), a.t.transpose();
      a.first = (a.first + 1) % capacity;
      a.phi = a.sample.head(p + 1).transpose();
      a.t = a.sample.tail(m).transpose();
    }
    a.interval.a.selfadjointView<Eigen::Lower>().rankUpdate(a.phi);
    a.interval.b.noalias() += a.phi * a.t.transpose();
    a.interval.c += a.t.cwiseAbs2();
    ++a.interval.n;
    a.interval.weighted_n += 1.0;
    if (a.interval.n == s.interval) Finish(a, k, t, slots, events);
  }
}

void Adaptation::Finish(Adapted& a, std::int64_t k, double t, std::vector<Slot>& slots,
                        EventWriter* events) {
  const AdaptSettings& s = *a.settings;
  LeastSquaresSums interval = std::move(a.interval);
  a.interval.Reset(a.trained.cols(), a.trained.rows());
  // rankUpdate filled the lower triangle.
  interval.a.triangularView<Eigen::StrictlyUpper>() = interval.a.transpose();
  const std::string& section = slots[a.slot].stage->section();
  const auto retain = [&](LeastSquaresSums sums) {
    a.reference.push_back(std::move(sums));
    while (a.reference.size() > s.reference) a.reference.pop_front();
  };
  // The first interval makes the reference; later ones are judged against it.
  if (a.reference.empty()) {
    retain(std::move(interval));
    ++a.idle;
    return;
  }
  LeastSquaresSums reference;
  reference.Reset(a.trained.cols(), a.trained.rows());
  for (const auto& r : a.reference) reference.Add(r);
  // The age of the centre of the fit's data, in intervals before this one's end, plus half an
  // interval: how far behind the plant a fit to these data is while it is in use.
  const double kept = static_cast<double>(a.reference.size());
  const double lag =
      (0.5 + s.rehearse * kept * (kept + 2.0) / 2.0) / (1.0 + s.rehearse * kept) + 0.5;
  const Eigen::MatrixXd level = a.level;
  // Judged and fitted from the level, the last layer the data support; the model runs ahead of
  // it by the trend.
  const Eigen::VectorXd rms = reference.Mse(level).cwiseSqrt().cwiseMax(1e-12);
  const Eigen::VectorXd mean = interval.MeanError(level);
  const double offset = (mean.cwiseAbs().array() / a.healthy.array()).maxCoeff();
  if (offset <= s.dead_zone) {
    retain(std::move(interval));
    ++a.idle;
  } else {
    // One damped least-squares step on this interval and the reference. The damping is measured
    // where the model works, over its whole training envelope: with E the mean of phi phi' over
    // the training data, |E^(1/2) d|^2 is the mean square change there of an output whose
    // weights move by d. The step d_j of output j, within the columns of V_j (every weight, or
    // the gain, the offset, the square and the modes: the level's weights w_j, the bias, the fit
    // q_j of the output's square where `curvature` names the model, and the leading modes of
    // phi), is V_j x with
    //   V_j' (A + mu n E) V_j x = V_j' (b_j - A w_j),
    // the minimum of the squared error plus mu n times that change.
    LeastSquaresSums fit = reference;
    fit.Scale(s.rehearse);
    fit.Add(interval);
    const double mu = s.damping * fit.weighted_n;
    const Eigen::MatrixXd normal = fit.a + mu * a.envelope;
    const Eigen::Index features = level.cols();
    Eigen::MatrixXd step(level.rows(), features);
    for (Eigen::Index j = 0; j < level.rows(); ++j) {
      const Eigen::VectorXd w = level.row(j).transpose();
      Eigen::MatrixXd v;
      if (s.gain_only) {
        // An orthonormal basis of span{w, bias, the square's direction, modes} (one may lie in
        // the span of the others).
        const Eigen::Index modes = a.modes.cols(), extra = a.curvature.size() > 0 ? 1 : 0;
        Eigen::MatrixXd span = Eigen::MatrixXd::Zero(features, 2 + extra + modes);
        span.col(0) = w.normalized();
        span(features - 1, 1) = 1.0;
        if (extra > 0) span.col(2) = a.curvature.col(j).normalized();
        span.rightCols(modes) = a.modes;
        const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(span);
        v = qr.householderQ() * Eigen::MatrixXd::Identity(features, qr.rank());
      } else {
        v = Eigen::MatrixXd::Identity(features, features);
      }
      const Eigen::MatrixXd reduced = v.transpose() * normal * v;
      const Eigen::VectorXd x = reduced.ldlt().solve(v.transpose() * (fit.b.col(j) - fit.a * w));
      step.row(j) = (v * x).transpose();
    }
    // The RMS change of each output over the training envelope, in RMS errors on the reference.
    const double change = EnvelopeChange(a.envelope, step, rms);
    bool bounded = false;
    if (s.guards && change > s.max_change) {
      step *= s.max_change / change;
      bounded = true;
    }
    const Eigen::MatrixXd candidate = level + step;
    const Eigen::VectorXd before = reference.Mse(level), after = reference.Mse(candidate);
    const double worse = ((after.array() - before.array()) / before.array().max(1e-300)).maxCoeff();
    const std::string detail = "change=" + Format(bounded ? s.max_change : change) +
                               " mean=" + Format(offset) +
                               " reference_mse=" + (worse >= 0 ? "+" : "") + Format(100.0 * worse) +
                               "% samples=" + std::to_string(interval.n);
    if (s.guards && worse > s.tolerance) {
      ++a.rejected;
      if (events != nullptr) events->Write(k, t, "adapt_rejected", section, detail);
      // The interval is not retained: it may hold what the model should not learn.
    } else {
      a.level = candidate;
      ++a.accepted;
      if (bounded) ++a.bounded;
      if (events != nullptr)
        events->Write(k, t, bounded ? "adapt_bounded" : "adapt", section, detail);
      retain(std::move(interval));
    }
  }
  // The model leads the level by its smoothed rate over the fit's lag. Where no step was taken,
  // the lead alone moves it, and that is an event too.
  Eigen::MatrixXd next = a.level;
  if (s.trend > 0) {
    a.rate = (1.0 - s.trend) * a.rate + s.trend * (a.level - level);
    next += lag * a.rate;
  }
  if (next == a.weights) return;
  if (a.level == level) {
    ++a.trend_moves;
    if (events != nullptr) {
      events->Write(k, t, "adapt_trend", section,
                    "change=" + Format(EnvelopeChange(a.envelope, next - a.weights, rms)) +
                        " lead=" + Format(lag));
    }
  }
  Apply(a, next, slots);
}

nlohmann::json Adaptation::Report() const {
  nlohmann::json report = nlohmann::json::object();
  for (const Adapted& a : models_) {
    const Eigen::MatrixXd change = a.weights - a.trained;
    report[a.model] = {{"section", a.settings->section},
                       {"updates", a.accepted},
                       {"bounded", a.bounded},
                       {"rejected", a.rejected},
                       {"intervals_without_update", a.idle},
                       {"trend_moves", a.trend_moves},
                       {"output_layer_change", change.norm()}};
  }
  return report;
}

std::vector<std::string> Adaptation::models() const {
  std::vector<std::string> names;
  for (const Adapted& a : models_) names.push_back(a.model);
  return names;
}

}  // namespace fdi::chain
