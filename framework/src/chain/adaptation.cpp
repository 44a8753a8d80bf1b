#include "adaptation.hpp"

#include <Eigen/Cholesky>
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
    s.Add("hold_off", 600.0, "s",
          "After any alarm, nothing is gathered for this long (the interval under way is "
          "dropped at the alarm)")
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
    s.damping = p.GetDouble("damping");
    s.max_change = p.GetDouble("max_change");
    s.tolerance = p.GetDouble("tolerance");
    s.dead_zone = p.GetDouble("dead_zone");
    s.reference = static_cast<std::size_t>(p.GetInt("reference"));
    s.rehearse = p.GetDouble("rehearse");
    s.guards = p.GetBool("guards");
    s.gain_only = p.GetString("update") == "gain";
    if (s.models.empty()) {
      throw ConfigError(config.Origin(section) + ": [" + section +
                        "] models is empty: name the [model.NAME] sections to adapt.");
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
    a.weights = a.trained;
    a.offset = view.output_offset;
    a.scale = view.output_scale;
    a.phi = Eigen::VectorXd::Zero(features);
    a.t = Eigen::VectorXd::Zero(m);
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
  }
}

void Adaptation::Reset(std::vector<Slot>& slots) {
  for (Adapted& a : models_) {
    if (a.weights != a.trained) {
      auto& model = static_cast<Model&>(*slots[a.slot].stage);
      const Eigen::Index p = a.trained.cols() - 1;
      model.SetOutputLayer(a.trained.leftCols(p), a.trained.col(p));
      for (const std::size_t c : a.consumers) {
        slots[c].stage->BindNetwork(model.section(), *model.network_view());
      }
      a.weights = a.trained;
    }
    a.interval.Reset(a.trained.cols(), a.trained.rows());
    a.reference.clear();
    a.hold_until = 0;
    a.accepted = a.bounded = a.rejected = a.idle = 0;
  }
}

void Adaptation::Observe(std::int64_t k, double t, const Wiring& wiring, std::vector<Slot>& slots,
                         bool alarm, bool blind, EventWriter* events) {
  for (Adapted& a : models_) {
    const AdaptSettings& s = *a.settings;
    if (s.guards && alarm) {
      // The interval may hold the fault's first samples: drop it, and wait.
      if (a.interval.n > 0) a.interval.Reset(a.trained.cols(), a.trained.rows());
      a.hold_until = k + 1 + s.hold_off;
      continue;
    }
    if (k < a.hold_until || blind) continue;
    const Slot& slot = slots[a.slot];
    const Eigen::Index p = a.phi.size() - 1;
    ModelOf(slot).OutputLayerInputs(slot.in,
                                    std::span<double>(a.phi.data(), static_cast<std::size_t>(p)));
    a.phi[p] = 1.0;
    for (Eigen::Index j = 0; j < a.t.size(); ++j) {
      a.t[j] = (wiring.bus[static_cast<std::size_t>(a.targets[static_cast<std::size_t>(j)])] -
                a.offset[j]) /
               a.scale[j];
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
  auto& model = static_cast<Model&>(*slots[a.slot].stage);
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
  const Eigen::VectorXd rms = reference.Mse(a.weights).cwiseSqrt().cwiseMax(1e-12);
  const Eigen::VectorXd mean = interval.MeanError(a.weights);
  const double offset = (mean.cwiseAbs().array() / a.healthy.array()).maxCoeff();
  if (offset <= s.dead_zone) {
    retain(std::move(interval));
    ++a.idle;
    return;
  }
  // One damped least-squares step on this interval and the reference. The damping is measured
  // where the model works, over its whole training envelope: with E the mean of phi phi' over the
  // training data, |E^(1/2) d|^2 is the mean square change there of an output whose weights move
  // by d. The step d_j of output j, within the columns of V_j (every weight, or the gain and the
  // offset: the current weights w_j and the bias), is V_j x with
  //   V_j' (A + mu n E) V_j x = V_j' (b_j - A w_j),
  // the minimum of the squared error plus mu n times that change.
  LeastSquaresSums fit = reference;
  fit.Scale(s.rehearse);
  fit.Add(interval);
  const double mu = s.damping * fit.weighted_n;
  const Eigen::MatrixXd normal = fit.a + mu * a.envelope;
  const Eigen::Index features = a.weights.cols();
  Eigen::MatrixXd step(a.weights.rows(), features);
  for (Eigen::Index j = 0; j < a.weights.rows(); ++j) {
    const Eigen::VectorXd w = a.weights.row(j).transpose();
    Eigen::MatrixXd v;
    if (s.gain_only) {
      v = Eigen::MatrixXd::Zero(features, 2);
      v.col(0) = w;
      v(features - 1, 1) = 1.0;
    } else {
      v = Eigen::MatrixXd::Identity(features, features);
    }
    const Eigen::MatrixXd reduced = v.transpose() * normal * v;
    const Eigen::VectorXd x = reduced.ldlt().solve(v.transpose() * (fit.b.col(j) - fit.a * w));
    step.row(j) = (v * x).transpose();
  }
  // The RMS change of each output over the training envelope, in RMS errors on the reference.
  double change = 0.0;
  for (Eigen::Index j = 0; j < step.rows(); ++j) {
    const Eigen::VectorXd d = step.row(j).transpose();
    change = std::max(change, std::sqrt(std::max(0.0, d.dot(a.envelope * d))) / rms[j]);
  }
  bool bounded = false;
  if (s.guards && change > s.max_change) {
    step *= s.max_change / change;
    change = s.max_change;
    bounded = true;
  }
  const Eigen::MatrixXd candidate = a.weights + step;
  const Eigen::VectorXd before = reference.Mse(a.weights), after = reference.Mse(candidate);
  const double worse = ((after.array() - before.array()) / before.array().max(1e-300)).maxCoeff();
  const std::string detail = "change=" + Format(change) + " mean=" + Format(offset) +
                             " reference_mse=" + (worse >= 0 ? "+" : "") + Format(100.0 * worse) +
                             "% samples=" + std::to_string(interval.n);
  if (s.guards && worse > s.tolerance) {
    ++a.rejected;
    if (events != nullptr) events->Write(k, t, "adapt_rejected", model.section(), detail);
    return;  // the interval is not retained: it may hold what the model should not learn
  }
  const Eigen::Index p = candidate.cols() - 1;
  model.SetOutputLayer(candidate.leftCols(p), candidate.col(p));
  for (const std::size_t c : a.consumers) {
    slots[c].stage->BindNetwork(model.section(), *model.network_view());
  }
  a.weights = candidate;
  ++a.accepted;
  if (bounded) ++a.bounded;
  if (events != nullptr) {
    events->Write(k, t, bounded ? "adapt_bounded" : "adapt", model.section(), detail);
  }
  retain(std::move(interval));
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
