#pragma once

// Online adaptation of the chain's models to slow change of the plant ([adapt.NAME] sections;
// docs/adaptation.md). Each adapted model's network view ends in a layer that is linear in its
// weights, y = scale .* (W phi + b) + offset with phi the last hidden layer's outputs; the
// adaptation gathers, over intervals of fault-free operation, the sums that least squares needs
// (sum phi phi', sum phi t', sum t^2), and at the end of an interval whose mean error is off zero
// it solves for the last layer that fits this interval and the retained reference intervals,
// damped toward the level, the last layer fitted so far (one Levenberg-Marquardt step, exact where
// the model is linear in the weights). The model runs ahead of the level by the level's smoothed
// rate times the fit's lag. The guards: samples wait out a quarantine before they are gathered,
// an alarm drops the waiting ones and nothing is gathered while a test alarms nor for a hold-off
// after; each update's change of the output is bounded; and an update that worsens the error on
// the reference intervals is rejected. Every update is an event.

#include <cstdint>
#include <deque>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "fdi/config.hpp"
#include "fdi/params.hpp"
#include "stages.hpp"
#include "training.hpp"
#include "wiring.hpp"

namespace fdi {
class EventWriter;
}

namespace fdi::chain {

const ParamSchema& AdaptSchema();

/// The least-squares sums of one interval, in the model's scaled output units: phi has a last
/// entry 1 (the bias).
struct LeastSquaresSums {
  Eigen::MatrixXd a;        // sum phi phi'       (P x P)
  Eigen::MatrixXd b;        // sum phi t'         (P x m)
  Eigen::VectorXd c;        // sum t .* t         (m)
  std::int64_t n = 0;       // samples
  double weighted_n = 0.0;  // samples times their weights (Scale)

  void Reset(Eigen::Index features, Eigen::Index outputs);
  void Add(const LeastSquaresSums& other);
  /// Weighs every sample by `weight`.
  void Scale(double weight);
  /// The mean square error of the last layer `w` (m x P, bias last) on these samples, per output.
  Eigen::VectorXd Mse(const Eigen::MatrixXd& w) const;
  /// The mean error (estimate minus target) of `w`, per output.
  Eigen::VectorXd MeanError(const Eigen::MatrixXd& w) const;
};

/// What the settings of one [adapt.NAME] section are.
struct AdaptSettings {
  std::string section;
  std::vector<std::string> models;
  std::int64_t interval = 0;    // samples gathered per interval
  std::int64_t hold_off = 0;    // samples after an alarm
  std::int64_t quarantine = 0;  // samples each waits before it is gathered
  double damping = 0.0;
  double max_change = 0.0;
  double tolerance = 0.0;
  double dead_zone = 0.0;
  std::size_t reference = 0;  // intervals retained
  double rehearse = 1.0;
  bool guards = true;
  bool gain_only = true;               // update = gain: each step within span{w_j, bias}
  Eigen::Index modes = 0;              // update = gain: leading modes of phi that may move too
  std::vector<std::string> curvature;  // update = gain: models whose outputs' squares may move
  double trend = 0.0;                  // smoothing of the level's rate, per interval (0: no trend)
};

/// Every [adapt.NAME] section of a chain, bound to its slots and bus.
class Adaptation {
 public:
  /// Reads the sections; each model must be a model of the chain that is trainable and whose
  /// targets the plant writes, and in one section only. Resolved sections go to `resolved`.
  Adaptation(const Config& config, const std::vector<Slot>& slots, const Wiring& wiring,
             double sample_period, std::vector<Params>& resolved);

  bool empty() const { return models_.empty(); }
  /// Remembers each model's last layer as loaded or trained (each time the chain is made ready,
  /// so after training too); throws ConfigError for a model that cannot adapt.
  /// The envelope and the healthy spread of each model come from its training rows in `data`.
  void Prepare(std::vector<Slot>& slots, const TrainingData& data);
  /// Before a run: each model back to what Prepare remembered, every sum cleared.
  void Reset(std::vector<Slot>& slots);
  /// After the decision judged sample k: gathers this sample and ends an interval when it is
  /// full. `alarm`: any test alarms.
  /// `blind`: a gate is closed (the sample is skipped).
  void Observe(std::int64_t k, double t, const Wiring& wiring, std::vector<Slot>& slots, bool alarm,
               bool blind, EventWriter* events);
  /// Per adapted model: the updates accepted, bounded and rejected in the last run.
  nlohmann::json Report() const;
  /// The sections of the adapted models.
  std::vector<std::string> models() const;

 private:
  struct Adapted {
    const AdaptSettings* settings = nullptr;
    std::string model;  // its section
    std::size_t slot = 0;
    std::vector<int> targets;            // bus channels
    std::vector<std::size_t> consumers;  // slots that read the model's network
    Eigen::VectorXd offset, scale;       // of the view's outputs
    Eigen::MatrixXd trained;             // the last layer as prepared (m x P, bias last)
    Eigen::MatrixXd weights;             // the last layer now: the level, led by the trend
    Eigen::MatrixXd level;               // the last layer the data of the last intervals fit
    Eigen::MatrixXd rate;                // the level's smoothed change per interval
    Eigen::MatrixXd envelope;            // mean phi phi' over the training rows (P x P)
    Eigen::MatrixXd modes;               // leading modes of phi over the training rows (P x k)
    Eigen::MatrixXd curvature;  // per output, the weights of its square's fit (P x m; 0 x 0: none)
    Eigen::VectorXd healthy;    // RMS of the trained model's interval mean errors
    Eigen::VectorXd phi, t;     // workspace
    Eigen::MatrixXd ring;       // samples waiting out the quarantine: [phi' t'] rows
    Eigen::RowVectorXd sample;  // workspace: the sample leaving the ring
    Eigen::Index first = 0, waiting = 0;  // the ring's oldest row and its count
    LeastSquaresSums interval;
    std::deque<LeastSquaresSums> reference;
    std::int64_t hold_until = 0;  // gather from this sample on
    std::int64_t accepted = 0, bounded = 0, rejected = 0, idle = 0, trend_moves = 0;
  };
  void Finish(Adapted& a, std::int64_t k, double t, std::vector<Slot>& slots, EventWriter* events);
  /// Makes `weights` the model's last layer and rebinds the thresholds that read its network.
  void Apply(Adapted& a, const Eigen::MatrixXd& weights, std::vector<Slot>& slots);

  std::vector<AdaptSettings> settings_;
  std::vector<Adapted> models_;
};

}  // namespace fdi::chain
