// The confusion matrix of each chain of a campaign (true fault type against what the chain
// answered), and its place in the report: bench.md, confusion.csv, bench.json and a heat map.

#include "confusion.hpp"

#include <algorithm>
#include <array>
#include <sstream>

#include "bench_text.hpp"
#include "fdi/error.hpp"
#include "fdi/io.hpp"

namespace fdi {

namespace {

using bench_text::CsvField;
using bench_text::Full;
using bench_text::GnuplotString;

// The answers that are no fault, in the order of the last columns.
const std::array<std::string, 4> kOtherAnswers{"unknown", "ambiguous", "not isolated", "missed"};

bool IsOtherAnswer(const std::string& answer) {
  return std::find(kOtherAnswers.begin(), kOtherAnswers.end(), answer) != kOtherAnswers.end();
}

std::size_t IndexOf(const std::vector<std::string>& names, const std::string& name) {
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

// The episodes of chain c, over all its runs.
std::vector<const EpisodeResult*> ChainEpisodes(const BenchResults& results, std::size_t c) {
  std::vector<const EpisodeResult*> episodes;
  const std::size_t runs = results.runs.size();
  for (std::size_t r = 0; r < runs; ++r) {
    for (const auto& e : results.results[c * runs + r].metrics.episodes) episodes.push_back(&e);
  }
  return episodes;
}

}  // namespace

std::string ConfusionAnswer(const EpisodeResult& episode) {
  if (!episode.detected) return "missed";
  if (episode.isolated_as.empty()) return "not isolated";
  return episode.isolated_as;
}

std::vector<BenchConfusion> ComputeConfusion(const BenchResults& results) {
  FDI_DEMAND(results.jobs.size() == results.chains.size() * results.runs.size(),
             "the confusion matrices need every job (merge the shards first)");
  std::vector<BenchConfusion> out;
  for (std::size_t c = 0; c < results.chains.size(); ++c) {
    const auto episodes = ChainEpisodes(results, c);
    BenchConfusion m;
    m.chain = results.chains[c].name;
    for (const EpisodeResult* e : episodes) {
      m.faults.push_back(e->fault);
      const std::string answer = ConfusionAnswer(*e);
      if (!IsOtherAnswer(answer)) m.answers.push_back(answer);
    }
    for (auto* names : {&m.faults, &m.answers}) {
      std::sort(names->begin(), names->end());
      names->erase(std::unique(names->begin(), names->end()), names->end());
    }
    m.answers.insert(m.answers.end(), kOtherAnswers.begin(), kOtherAnswers.end());
    m.episodes.assign(m.faults.size(), std::vector<std::int64_t>(m.answers.size(), 0));
    for (const EpisodeResult* e : episodes) {
      ++m.episodes[IndexOf(m.faults, e->fault)][IndexOf(m.answers, ConfusionAnswer(*e))];
    }
    out.push_back(std::move(m));
  }
  return out;
}

void PrintConfusionTable(std::ostream& out, const BenchConfusion& confusion) {
  if (confusion.faults.empty()) {
    out << "No fault episode.\n";
    return;
  }
  out << "| fault |";
  for (const auto& a : confusion.answers) out << " " << a << " |";
  out << "\n| --- |";
  for (std::size_t k = 0; k < confusion.answers.size(); ++k) out << " ---: |";
  out << "\n";
  for (std::size_t f = 0; f < confusion.faults.size(); ++f) {
    out << "| " << confusion.faults[f] << " |";
    for (const std::int64_t n : confusion.episodes[f]) out << " " << n << " |";
    out << "\n";
  }
}

namespace confusion_report {

namespace {

std::string Csv(const std::vector<BenchConfusion>& confusion) {
  std::string csv = "chain,fault,answer,episodes\n";
  for (const auto& m : confusion) {
    for (std::size_t f = 0; f < m.faults.size(); ++f) {
      for (std::size_t a = 0; a < m.answers.size(); ++a) {
        csv += CsvField(m.chain) + "," + CsvField(m.faults[f]) + "," + CsvField(m.answers[a]) +
               "," + std::to_string(m.episodes[f][a]) + "\n";
      }
    }
  }
  return csv;
}

// Tics at 0, 1, ... named by `names`.
std::string Tics(const std::string& axis, const std::vector<std::string>& names) {
  std::string tics = "set " + axis + " (";
  for (std::size_t k = 0; k < names.size(); ++k) {
    tics += (k == 0 ? "" : ", ") + GnuplotString(names[k]) + " " + std::to_string(k);
  }
  return tics + ")\n";
}

// The heat map of one chain: a cell per fault and answer, coloured by the share of the fault's
// episodes, with the count written in it.
std::string Script(const BenchConfusion& m, const std::string& campaign, std::size_t n) {
  const std::string name = Stem(n);
  const std::size_t rows = m.faults.size(), columns = m.answers.size();
  std::string gp = "# fdi bench: confusion matrix of chain " + m.chain +
                   ", episodes per true fault and answer (written by fdi bench; `gnuplot " + name +
                   ".gp`).\nreset\n";
  gp += "set terminal pngcairo size " + std::to_string(360 + 130 * columns) + "," +
        std::to_string(260 + 60 * rows) + " font \",11\" noenhanced\nset output \"" + name +
        ".png\"\nset title " + GnuplotString("Campaign " + campaign + ": " + m.chain) + "\n";
  if (rows == 0)
    return gp + "set label 1 \"no fault episode\" at graph 0.4, graph 0.5\n" + "plot NaN notitle\n";
  // A cell per unit square around (answer, fault); the first fault on top.
  gp += "set xlabel \"answer\"\nset ylabel \"true fault\"\nset xrange [-0.5:" +
        Full(static_cast<double>(columns) - 0.5) + "]\nset yrange [" +
        Full(static_cast<double>(rows) - 0.5) +
        ":-0.5]\nset xtics rotate by -20 left\nset tics scale 0\n" + Tics("xtics", m.answers) +
        Tics("ytics", m.faults) +
        "set cbrange [0:1]\nset cblabel \"share of the fault's episodes\"\n"
        "set palette defined (0 \"#ffffff\", 1 \"#4a90d9\")\n$m << EOD\n";
  for (std::size_t f = 0; f < rows; ++f) {
    std::int64_t total = 0;
    for (const std::int64_t count : m.episodes[f]) total += count;
    for (std::size_t a = 0; a < columns; ++a) {
      const double share = static_cast<double>(m.episodes[f][a]) / static_cast<double>(total);
      gp += std::to_string(a) + " " + std::to_string(f) + " " + Full(share) + " " +
            std::to_string(m.episodes[f][a]) + "\n";
    }
  }
  return gp +
         "EOD\nplot $m using 1:2:3 with image notitle, \\\n"
         "     $m using 1:2:(sprintf(\"%d\", $4)) with labels notitle\n";
}

}  // namespace

std::string Markdown(const std::vector<BenchConfusion>& confusion) {
  std::ostringstream md;
  md << "\n## Confusion matrices\n\nEpisodes per true fault (rows) and what the chain answered "
        "(columns): the isolation label it gave (a fault, or faults sharing one signature as "
        "`a|b`), `unknown` (no fault explains the alarms), `ambiguous` (several faults explain "
        "them equally), `not isolated` (detected, without a label) or `missed` (not detected).\n";
  for (const auto& m : confusion) {
    md << "\n### " << m.chain << "\n\n";
    PrintConfusionTable(md, m);
  }
  return md.str();
}

nlohmann::json Json(const std::vector<BenchConfusion>& confusion) {
  nlohmann::json array = nlohmann::json::array();
  for (const auto& m : confusion) {
    array.push_back({{"chain", m.chain},
                     {"faults", m.faults},
                     {"answers", m.answers},
                     {"episodes", m.episodes}});
  }
  return array;
}

void Write(const std::vector<BenchConfusion>& confusion, const std::string& campaign,
           const std::filesystem::path& folder) {
  WriteFileAtomically(folder / "confusion.csv", Csv(confusion));
  for (std::size_t c = 0; c < confusion.size(); ++c) {
    WriteFileAtomically(folder / (Stem(c + 1) + ".gp"), Script(confusion[c], campaign, c + 1));
  }
}

std::string Stem(std::size_t n) {
  return "confusion-" + std::to_string(n);
}

}  // namespace confusion_report

}  // namespace fdi
