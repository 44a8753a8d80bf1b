// The bench report: the comparison table (bench.md, bench.csv, bench.json), the detection /
// false-alarm curve and the delay distributions (CSV and gnuplot scripts), and their plots.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <map>
#include <sstream>

#include "bench_text.hpp"
#include "confusion.hpp"
#include "fdi/bench.hpp"
#include "fdi/io.hpp"
#include "sensitivity.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {

using bench_text::CsvField;
using bench_text::Full;
using bench_text::GnuplotString;
using bench_text::kNaN;

// `precision` significant digits; "-" for NaN.
std::string Number(double value, int precision = 3) {
  if (std::isnan(value)) return "-";
  std::ostringstream text;
  text << std::setprecision(precision) << value;
  return text.str();
}

nlohmann::json NumberOrNull(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

// Twelve colours that stay apart (gnuplot's default set repeats after eight).
constexpr int kStyles = 12;
const std::string kLineColours =
    "set style line 1 lc rgb \"#1f77b4\"\nset style line 2 lc rgb \"#d62728\"\n"
    "set style line 3 lc rgb \"#2ca02c\"\nset style line 4 lc rgb \"#ff7f0e\"\n"
    "set style line 5 lc rgb \"#9467bd\"\nset style line 6 lc rgb \"#8c564b\"\n"
    "set style line 7 lc rgb \"#e377c2\"\nset style line 8 lc rgb \"#7f7f7f\"\n"
    "set style line 9 lc rgb \"#bcbd22\"\nset style line 10 lc rgb \"#17becf\"\n"
    "set style line 11 lc rgb \"#000000\"\nset style line 12 lc rgb \"#aec7e8\"\n";
// Where a chain without false alarms sits on the curve's log axis: here, or lower, at half the
// power of ten below the smallest rate of the campaign's chains.
constexpr double kNoFalseAlarm = 0.01;

std::string BenchCsv(const std::vector<BenchFigures>& figures) {
  std::string csv =
      "chain,fault,runs,episodes,detected,detection_rate,median_delay_s,p90_delay_s,"
      "isolation_accuracy,held_rate,false_alarms,fault_free_h,false_alarms_per_hour,blind_share,"
      "us_per_sample\n";
  for (const auto& f : figures) {
    csv += CsvField(f.chain) + "," + CsvField(f.fault) + "," + std::to_string(f.runs) + "," +
           std::to_string(f.episodes) + "," + std::to_string(f.detected) + "," +
           Full(f.detection_rate) + "," + Full(f.median_delay_s) + "," + Full(f.p90_delay_s) + "," +
           Full(f.isolation_accuracy) + "," + Full(f.held_rate) + "," +
           std::to_string(f.false_alarms) + "," + Full(f.fault_free_h) + "," +
           Full(f.false_alarms_per_hour) + "," + Full(f.blind_share) + "," + Full(f.us_per_sample) +
           "\n";
  }
  return csv;
}

nlohmann::json FiguresJson(const std::vector<BenchFigures>& figures) {
  nlohmann::json figure_array = nlohmann::json::array();
  for (const auto& f : figures) {
    figure_array.push_back({{"chain", f.chain},
                            {"fault", f.fault},
                            {"runs", f.runs},
                            {"episodes", f.episodes},
                            {"detected", f.detected},
                            {"detection_rate", NumberOrNull(f.detection_rate)},
                            {"median_delay_s", NumberOrNull(f.median_delay_s)},
                            {"p90_delay_s", NumberOrNull(f.p90_delay_s)},
                            {"isolation_accuracy", NumberOrNull(f.isolation_accuracy)},
                            {"held_rate", NumberOrNull(f.held_rate)},
                            {"false_alarms", f.false_alarms},
                            {"fault_free_h", f.fault_free_h},
                            {"false_alarms_per_hour", NumberOrNull(f.false_alarms_per_hour)},
                            {"blind_share", NumberOrNull(f.blind_share)},
                            {"us_per_sample", NumberOrNull(f.us_per_sample)}});
  }
  return figure_array;
}

// bench.md, bench.csv and bench.json: the figures, the confusion matrices, the sensitivity.
void WriteTables(const BenchResults& results, const std::vector<BenchFigures>& figures,
                 const std::vector<BenchConfusion>& confusion,
                 const std::vector<BenchSensitivity>& sensitivity, const fs::path& folder) {
  std::ostringstream md;
  md << "# fdi bench: " << results.campaign << "\n\n" << results.runs.size() << " runs per chain";
  if (!results.target.empty()) md << "; curve and delays for `" << results.target << "`";
  md << ".\n\n";
  PrintBenchTable(md, figures);
  md << confusion_report::Markdown(confusion);
  md << sensitivity_report::Markdown(sensitivity);
  WriteFileAtomically(folder / "bench.md", md.str());
  WriteFileAtomically(folder / "bench.csv", BenchCsv(figures));
  nlohmann::json json = results.ToJson();
  json["figures"] = FiguresJson(figures);
  json["confusion"] = confusion_report::Json(confusion);
  json["sensitivity"] = sensitivity_report::Json(sensitivity);
  WriteFileAtomically(folder / "bench.json", json.dump(1) + "\n");
}

// Each chain's figures for the target fault, and its first figures (those of every fault share
// the chain's false alarms).
struct ChainFigures {
  std::map<std::string, const BenchFigures*> target_of, any_of;

  ChainFigures(const std::vector<BenchFigures>& figures, const std::string& target) {
    for (const auto& f : figures) {
      any_of.emplace(f.chain, &f);
      if (f.fault == target) target_of[f.chain] = &f;
    }
  }
  double false_alarms_per_hour(const std::string& chain) const {
    return any_of.at(chain)->false_alarms_per_hour;
  }
};

std::string CurveScriptHead(const BenchResults& results, double no_false_alarm) {
  return "# fdi bench: detection rate of " + results.target +
         " against false alarms per hour, per chain (written by fdi bench; `gnuplot "
         "curve.gp`).\n"
         "set terminal pngcairo size 1000,650 font \",11\" noenhanced\nset output \"curve.png\"\n"
         "set title " +
         GnuplotString("Campaign " + results.campaign + ": " + results.target) +
         "\nset xlabel \"false alarms per hour of fault-free time (log; none drawn at " +
         parse::Format(no_false_alarm) +
         ")\"\nset logscale x\nset ylabel \"detection rate\"\nset yrange [-0.02:1.05]\n"
         "set key outside right\nset grid\n" +
         kLineColours;
}

// The curve: per family, detection rate of the target fault against false alarms per hour, one
// point per swept value (one point for a chain that is not swept). curve.csv and curve.gp.
void WriteCurve(const BenchResults& results, const ChainFigures& figures, const fs::path& folder) {
  std::vector<std::string> families;
  for (const auto& c : results.chains) {
    if (std::find(families.begin(), families.end(), c.family) == families.end()) {
      families.push_back(c.family);
    }
  }
  // Chains without a false alarm are drawn on the log axis below every chain that has some.
  double no_false_alarm = kNoFalseAlarm;
  for (const auto& c : results.chains) {
    const double fa = figures.false_alarms_per_hour(c.name);
    if (fa > 0.0 && std::isfinite(fa)) {
      no_false_alarm = std::min(no_false_alarm, 0.5 * std::pow(10.0, std::floor(std::log10(fa))));
    }
  }
  std::string curve = "family,sweep_key,sweep_value,chain,false_alarms_per_hour,detection_rate\n";
  std::string curve_gp = CurveScriptHead(results, no_false_alarm);
  std::string plots;
  for (std::size_t k = 0; k < families.size(); ++k) {
    std::string block = "$f" + std::to_string(k) + " << EOD\n";
    int points = 0;
    for (const auto& c : results.chains) {
      if (c.family != families[k]) continue;
      const auto it = figures.target_of.find(c.name);
      const double fa = figures.false_alarms_per_hour(c.name);
      const double rate = it != figures.target_of.end() ? it->second->detection_rate : kNaN;
      curve += CsvField(c.family) + "," + CsvField(c.sweep_key) + "," + CsvField(c.sweep_value) +
               "," + CsvField(c.name) + "," + Full(fa) + "," + Full(rate) + "\n";
      if (std::isfinite(fa) && std::isfinite(rate)) {
        block += Full(fa > 0.0 ? fa : no_false_alarm) + " " + Full(rate) + "\n";
        ++points;
      }
    }
    curve_gp += block + "EOD\n";
    // A swept chain is a line; a single chain a larger mark. Colour and mark differ per chain.
    const std::string style = std::string(points > 1 ? " with linespoints" : " with points") +
                              " ls " + std::to_string(k % kStyles + 1) + " pt " +
                              std::to_string(k % 13 + 1) + (points > 1 ? "" : " ps 2");
    plots += std::string(plots.empty() ? "plot " : ", \\\n     ") + "$f" + std::to_string(k) +
             " using 1:2" + style + " title " + GnuplotString(families[k]);
  }
  curve_gp += plots + "\n";
  WriteFileAtomically(folder / "curve.csv", curve);
  WriteFileAtomically(folder / "curve.gp", curve_gp);
}

// The chains the delay plot shows: every chain that is not swept and, of a swept chain, the
// point whose false-alarm rate is nearest (in ratio) to that of the campaign's first chain, so
// the chains are compared at one false-alarm budget.
std::vector<bool> ShownChains(const BenchResults& results, const ChainFigures& figures) {
  std::vector<bool> shown(results.chains.size(), false);
  const double reference = figures.false_alarms_per_hour(results.chains.front().name);
  const auto distance = [&](std::size_t c) {
    const double fa = figures.false_alarms_per_hour(results.chains[c].name);
    if (!std::isfinite(fa) || !std::isfinite(reference)) return 0.0;
    return std::abs(std::log((fa + kNoFalseAlarm) / (reference + kNoFalseAlarm)));
  };
  std::map<std::string, std::size_t> nearest;
  for (std::size_t c = 0; c < results.chains.size(); ++c) {
    if (results.chains[c].sweep_key.empty()) {
      shown[c] = true;
      continue;
    }
    const auto [it, fresh] = nearest.emplace(results.chains[c].family, c);
    if (!fresh && distance(c) < distance(it->second)) it->second = c;
  }
  for (const auto& [family, c] : nearest) shown[c] = true;
  return shown;
}

std::string DelaysScriptHead(const BenchResults& results, const ChainFigures& figures) {
  const std::string& first = results.chains.front().name;
  return "# fdi bench: distribution of the detection delay of " + results.target +
         " per chain (written by fdi bench; `gnuplot delays.gp`).\n"
         "set terminal pngcairo size 1000,650 font \",11\" noenhanced\nset output \"delays.png\"\n"
         "set title " +
         GnuplotString("Campaign " + results.campaign + ": delay of " + results.target) +
         "\nset xlabel \"detection delay [s]\"\nset ylabel \"share of episodes detected by then\"\n"
         "set yrange [0:1.02]\nset key outside right\nset grid\n" +
         kLineColours + "set label 1 " +
         GnuplotString("swept chains at the false-alarm rate nearest " +
                       Number(figures.false_alarms_per_hour(first)) + " / h (" + first + ")") +
         " at graph 0.02, graph 0.96\n";
}

// The detected episodes' delays of the target fault of chain c, ascending, and the number of
// its episodes.
std::vector<double> TargetDelays(const BenchResults& results, std::size_t c,
                                 std::int64_t& episodes) {
  std::vector<double> d;
  episodes = 0;
  const std::size_t runs = results.runs.size();
  for (std::size_t r = 0; r < runs; ++r) {
    for (const auto& e : results.results[c * runs + r].metrics.episodes) {
      if (e.fault != results.target) continue;
      ++episodes;
      if (e.detected) d.push_back(e.delay_s);
    }
  }
  std::sort(d.begin(), d.end());
  return d;
}

// Delays of the target fault: the empirical distribution per shown chain. delays.csv and
// delays.gp.
void WriteDelays(const BenchResults& results, const ChainFigures& figures, const fs::path& folder) {
  const std::vector<bool> shown = ShownChains(results, figures);
  std::string delays = "chain,delay_s,fraction_detected_by\n";
  std::string delays_gp = DelaysScriptHead(results, figures);
  std::string plots;
  int drawn = 0;
  for (std::size_t c = 0; c < results.chains.size(); ++c) {
    if (!shown[c]) continue;
    std::int64_t episodes = 0;
    const std::vector<double> d = TargetDelays(results, c, episodes);
    const std::string& name = results.chains[c].name;
    std::string block = "$d" + std::to_string(c) + " << EOD\n0 0\n";
    for (std::size_t i = 0; i < d.size(); ++i) {
      const double fraction = static_cast<double>(i + 1) / static_cast<double>(episodes);
      delays += CsvField(name) + "," + Full(d[i]) + "," + Full(fraction) + "\n";
      block += Full(d[i]) + " " + Full(fraction) + "\n";
    }
    if (d.empty()) continue;
    delays_gp += block + "EOD\n";
    plots += std::string(plots.empty() ? "plot " : ", \\\n     ") + "$d" + std::to_string(c) +
             " using 1:2 with steps ls " + std::to_string(drawn++ % kStyles + 1) + " lw 2 title " +
             GnuplotString(name + " (" + Number(figures.false_alarms_per_hour(name)) + " / h)");
  }
  delays_gp += plots.empty()
                   ? "set label 2 \"no detection\" at graph 0.4, graph 0.5\nplot NaN notitle\n"
                   : plots + "\n";
  WriteFileAtomically(folder / "delays.csv", delays);
  WriteFileAtomically(folder / "delays.gp", delays_gp);
}

// curve.png, delays.png and the `chains` confusion-N.png from their scripts, with gnuplot; what
// could not be done, or "".
std::string DrawPlots(const fs::path& folder, std::size_t chains) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    return "gnuplot is not installed: curve.png, delays.png and confusion-N.png were not drawn "
           "(the scripts curve.gp, delays.gp and confusion-N.gp are in the folder).";
  }
  // One gnuplot for every confusion script: each starts with a reset.
  std::string confusion;
  for (std::size_t c = 1; c <= chains; ++c) confusion += " " + confusion_report::Stem(c) + ".gp";
  const std::string command =
      "cd " + ShellQuote(folder.string()) +
      " && gnuplot curve.gp 2>gnuplot.log && gnuplot delays.gp 2>>gnuplot.log" +
      (chains > 0 ? " && gnuplot" + confusion + " 2>>gnuplot.log" : "");
  if (std::system(command.c_str()) != 0) {
    return "gnuplot failed on curve.gp, delays.gp or confusion-N.gp (see gnuplot.log).";
  }
  std::error_code ec;
  if (fs::file_size(folder / "gnuplot.log", ec) == 0) fs::remove(folder / "gnuplot.log", ec);
  return "";
}

}  // namespace

void PrintBenchTable(std::ostream& out, const std::vector<BenchFigures>& figures) {
  out << "| chain | fault | runs | episodes | detected | detection rate | median delay [s] | "
         "p90 delay [s] | isolated right | alarm held | false alarms | false alarms / h | blind "
         "share | "
         "us / sample |\n"
      << "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
         "| ---: |\n";
  for (const auto& f : figures) {
    out << "| " << f.chain << " | " << (f.fault.empty() ? "-" : f.fault) << " | " << f.runs << " | "
        << f.episodes << " | " << f.detected << " | " << Number(f.detection_rate) << " | "
        << Number(f.median_delay_s, 6) << " | " << Number(f.p90_delay_s, 6) << " | "
        << Number(f.isolation_accuracy) << " | " << Number(f.held_rate) << " | " << f.false_alarms
        << " | " << Number(f.false_alarms_per_hour) << " | " << Number(f.blind_share) << " | "
        << Number(f.us_per_sample) << " |\n";
  }
}

std::string WriteBenchReport(const BenchResults& results, const fs::path& folder) {
  const auto figures = ComputeFigures(results);
  const auto confusion = ComputeConfusion(results);
  const auto sensitivity = ComputeSensitivity(results);
  WriteTables(results, figures, confusion, sensitivity, folder);
  const ChainFigures chain_figures(figures, results.target);
  WriteCurve(results, chain_figures, folder);
  WriteDelays(results, chain_figures, folder);
  confusion_report::Write(confusion, results.campaign, folder);
  sensitivity_report::Write(sensitivity, folder);
  return DrawPlots(folder, confusion.size());
}

}  // namespace fdi
