#pragma once

#include <compare>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fdi/export.hpp"

namespace fdi {

class EventWriter;

/// A residual test (`[test.NAME]`): one residual judged by a threshold's limits or by a change
/// detector run on it, optionally gated by change detectors on the inputs, labelled with the
/// faults it indicates.
struct TestSpec {
  std::string section;
  std::string residual;
  std::string threshold;  // section of a threshold, or ""
  std::string detector;   // section of a change detector, or ""
  std::vector<std::string> gates;
  std::vector<std::string> faults;
  /// Per fault, the direction of the alarm it sets off: +1 up (the residual above its limits, a
  /// detector's rise), -1 down, 0 either (`faults = a+ b- c`).
  std::vector<int> signs;
  double hold = 0.0;  // [s] an alarm stays on this long after its cause has gone
};

/// The faults of a test as a config writes them: `name+`, `name-` or `name`.
FDI_EXPORT std::vector<std::string> SignedFaults(const TestSpec& spec);

/// A test resolved to channels of the chain's bus.
struct JudgedTest {
  TestSpec spec;
  int residual = -1;
  int threshold = -1;  // the threshold's stage index (whose evaluation flag is read), or -1
  int lo = -1;         // the threshold's limit channels
  int hi = -1;
  int detector = -1;       // the detector's `active` channel, or -1
  int direction = -1;      // the detector's `direction` channel (+1, -1), or -1: not told
  std::vector<int> gates;  // the gates' `active` channels
  int alarm_channel = -1;  // where the decision writes the test's alarm (0 or 1)
  std::int64_t hold_samples = 0;
};

/// The decision stage: turns each test into an alarm at every sample, and the pattern of alarms
/// into an isolated fault through the fault-signature table (which tests each fault sets off).
///
/// - A threshold judges at its evaluations, and only when the gates were open at every sample
///   since its previous evaluation; between evaluations its alarm holds. A detector judges at
///   each sample. Nothing alarms while a gate is closed or during the warm-up.
/// - An alarm has a direction when its cause tells one: up above a threshold's hi, down below
///   its lo; a detector's `direction` channel. A test's alarm stays on `hold` after its cause.
/// - A fault explains a pattern when every alarmed test lists it, each with the direction the
///   alarm took (or no direction). Of the faults that explain it, the most specific (fewest
///   tests in its signature) wins; faults with equal signatures and signs share one label
///   ("a|b"). No fault explains it: "unknown"; several equally specific: "ambiguous".
/// - A fault whose size may take either sign (`either_sign`, a sensor bias) also explains the
///   pattern with every direction of its signature flipped, but not a mix of the two.
class FDI_EXPORT Decision {
 public:
  /// At most 64 tests. `blind_channel` is where the decision writes 1 while any gate is closed.
  /// With an `isolation_window` of W samples, a fault is isolated W samples after the first
  /// alarm, on every alarm and direction seen since, and the window closes when more than W
  /// samples have passed without an alarm; with 0, each sample's alarms are isolated.
  /// `either_sign` names the faults whose signatures also hold with every direction flipped.
  Decision(std::vector<JudgedTest> tests, int blind_channel, std::int64_t isolation_window = 0,
           const std::vector<std::string>& either_sign = {});

  const std::vector<JudgedTest>& tests() const { return tests_; }
  /// The isolation labels: one per fault signature (in order of signature), then "unknown" and
  /// "ambiguous".
  const std::vector<std::string>& labels() const { return labels_; }
  /// The label index of an alarm pattern (bit i: test i alarms; in `up`, its alarm went up, in
  /// `down` down, in neither it has no direction), or -1 for no alarm.
  int Isolate(std::uint64_t pattern, std::uint64_t up = 0, std::uint64_t down = 0) const;

  /// Clears the run state, before a run.
  void Reset();

  struct Verdict {
    bool alarm = false;  // any test alarms
    bool blind = false;  // any gate is closed
    int isolated = -1;   // label index, or -1
  };
  /// Judges sample k at time t: reads the bus, writes the alarm and blind channels, and writes
  /// changes to `events` (when not null). `evaluated[s]` says whether stage s (a threshold)
  /// produced new limits at this sample.
  Verdict Judge(std::int64_t k, double t, std::span<double> bus, std::span<const char> evaluated,
                bool warmup, EventWriter* events);

 private:
  struct State {
    bool open_since_evaluation = true;  // gates open at every sample since the last evaluation
    bool alarm = false;
    bool cause = false;  // the threshold's or detector's own alarm, before the hold
    int direction = 0;
    std::int64_t held_until = 0;  // the alarm holds before this sample
  };
  // A fault class: the tests that list it, and those where it goes up or down.
  struct Signature {
    std::uint64_t tests = 0;
    std::uint64_t up = 0;
    std::uint64_t down = 0;
    bool either = false;  // also with up and down swapped
    auto operator<=>(const Signature&) const = default;
  };
  // The alarm of test i at sample k, and its direction.
  std::pair<bool, int> Cause(std::size_t i, std::span<const double> bus,
                             std::span<const char> evaluated, bool judging);

  // The pattern to isolate at sample k, with `now` the alarms of this sample.
  const Signature& Windowed(std::int64_t k, const Signature& now);

  std::vector<JudgedTest> tests_;
  int blind_channel_;
  std::int64_t window_;
  std::vector<std::string> labels_;
  std::vector<std::pair<Signature, int>> signatures_;  // signature -> label
  int unknown_ = -1;
  int ambiguous_ = -1;
  // run state
  std::vector<State> state_;
  bool was_blind_ = false;
  int was_isolated_ = -1;
  Signature last_pattern_;
  int last_isolated_ = -1;
  bool window_open_ = false;
  std::int64_t opened_at_ = 0;
  std::int64_t last_alarm_ = 0;
  Signature seen_;  // every alarm and direction since the window opened
};

}  // namespace fdi
