// evaluate: the evaluation report docs/evaluation.md over ../shared/data (METRICS.md), made by
// scripts/evaluate.sh from a clean Release build of the committed tree.
//
//   extraction  masks/ and composites/ through evaluate_extraction (IoU beside GrabCut with
//               the true box), its summary lines quoted
//   two-pose    twopose/: compare_deformers with the true flow and mask — EPE and
//               reconstruction L1 per deformer beside OpenCV DIS (MEDIUM)
//   mirror      portraits/ and composites/: compare_deformers in mirror mode — ghosting ratio,
//               fold-over, temporal jump, fit rms, per deformer
//   faces       faces/ and portraits/ through evaluate_faces (the face metrics read by dlib on
//               the rendered frames), its table quoted; only with --faces-tool
//   timings     medians of the stage times over the runs above
//
// ERBF + LOESS (the paper's method, `erbf`) is set against every other deformer on every metric;
// each loss is listed in words.
//
// Usage: evaluate DATA_DIR -o REPORT.md --extraction-tool PATH [--faces-tool PATH]
//        [--commit HASH] [--build TEXT]
//        [--mirror-every N] [--twopose-every N] [--extraction-every N] [--only SUBSTRING]
// --*-every N keeps every N-th picture (sorted by name, from the first): an even subsample whose
// size the report states.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core/utils/logger.hpp>

#include "charanim/core/error.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/pipeline/compare.hpp"

namespace fs = std::filesystem;
using namespace charanim;

namespace {

struct Settings {
  fs::path data;
  fs::path output;
  fs::path extraction_tool;
  fs::path faces_tool;  // empty: no faces section
  std::string commit = "unknown";
  std::string build = "unknown";
  int mirror_every = 1, twopose_every = 1, extraction_every = 1;
  std::string only;
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::string fmt(double v, const char* format = "%.3f") {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string fmt(const std::optional<double>& v, const char* format = "%.3f") {
  return v ? fmt(*v, format) : "–";
}

template <class T>
std::vector<T> every(const std::vector<T>& v, int n) {
  std::vector<T> out;
  for (std::size_t i = 0; i < v.size(); i += static_cast<std::size_t>(n)) out.push_back(v[i]);
  return out;
}

std::vector<fs::path> pictures(const fs::path& dir, const std::string& only) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    if (f.find(".mask.") != std::string::npos || f.find(".ignore.") != std::string::npos ||
        f.find(".alpha.") != std::string::npos || f.find(".trimap.") != std::string::npos) {
      continue;
    }
    if (!only.empty() && f.find(only) == std::string::npos) continue;
    const fs::path ext = e.path().extension();
    if (ext == ".png" || ext == ".jpg") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string run_program(const std::string& command) {
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
  if (!pipe) throw Error(ErrorCode::internal, "cannot run " + command);
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe.get())) > 0) out.append(buf.data(), n);
  return out;
}

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

// One compare run: its result, or the error it ended with.
struct Run {
  std::string name;
  std::optional<CompareResult> result;
  std::string error;
  double seconds = 0;
};

Run run_compare(const fs::path& input, const CompareOptions& options, const std::string& name) {
  Run r;
  r.name = name;
  NullProgress quiet;
  const auto start = std::chrono::steady_clock::now();
  try {
    r.result = compare_deformers(input, options, quiet);
  } catch (const Error& e) {
    r.error = e.what();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "evaluate: %s %.1f s%s%s\n", name.c_str(), r.seconds,
               r.error.empty() ? "" : ": ", r.error.c_str());
  return r;
}

const std::vector<std::string>& deformer_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (DeformerKind k : kDeformerKinds) n.emplace_back(to_string(k));
    n.emplace_back("erbf (no detail)");
    return n;
  }();
  return names;
}

const DeformerComparison* find(const CompareResult& r, const std::string& name) {
  for (const DeformerComparison& d : r.deformers)
    if (d.name == name && d.error.empty()) return &d;
  return nullptr;
}

// A metric of one deformer on one run; nullopt where it is absent.
using Metric = std::optional<double> (*)(const DeformerComparison&);

struct MetricSpec {
  const char* title;
  Metric get;
  bool lower_is_better;
};

// The aggregate figure of a metric over runs, per deformer: median (or mean for EPE, L1).
struct Standing {
  std::string metric;
  std::map<std::string, double> value;  // per deformer
  // Paired: runs where both have the metric, erbf strictly better / worse than the other.
  std::map<std::string, std::array<int, 3>> paired;  // {erbf better, worse, n}
};

Standing standing(const std::vector<Run>& runs, const MetricSpec& m, bool use_mean,
                  bool (*keep)(const CompareResult&) = nullptr) {
  Standing s;
  s.metric = m.title;
  for (const std::string& name : deformer_names()) {
    std::vector<double> values;
    for (const Run& r : runs) {
      if (!r.result || (keep && !keep(*r.result))) continue;
      const DeformerComparison* d = find(*r.result, name);
      if (!d) continue;
      if (const auto v = m.get(*d); v && std::isfinite(*v)) values.push_back(*v);
    }
    s.value[name] = use_mean ? mean(values) : median(values);
    if (name == "erbf") continue;
    std::array<int, 3> p{0, 0, 0};
    for (const Run& r : runs) {
      if (!r.result || (keep && !keep(*r.result))) continue;
      const DeformerComparison* e = find(*r.result, "erbf");
      const DeformerComparison* o = find(*r.result, name);
      if (!e || !o) continue;
      const auto ve = m.get(*e), vo = m.get(*o);
      if (!ve || !vo || !std::isfinite(*ve) || !std::isfinite(*vo)) continue;
      ++p[2];
      const double diff = m.lower_is_better ? *vo - *ve : *ve - *vo;  // > 0: erbf better
      if (diff > 1e-9) ++p[0];
      if (diff < -1e-9) ++p[1];
    }
    s.paired[name] = p;
  }
  return s;
}

std::optional<double> g_ratio(const DeformerComparison& d) { return d.ratio; }
std::optional<double> g_fold(const DeformerComparison& d) { return d.foldover_fraction; }
std::optional<double> g_jump(const DeformerComparison& d) { return d.temporal_jump; }
std::optional<double> g_rms(const DeformerComparison& d) {
  return 0.5 * (d.rms_forward_px + d.rms_backward_px);
}
std::optional<double> g_ms(const DeformerComparison& d) { return d.fit_ms + d.detail_ms; }
std::optional<double> g_render(const DeformerComparison& d) { return d.render_ms; }
std::optional<double> g_epe(const DeformerComparison& d) { return d.epe_px; }
std::optional<double> g_l1(const DeformerComparison& d) { return d.reconstruction_l1; }

bool meaningful_ratio(const CompareResult& r) {  // METRICS.md: cross-dissolve ≥ 3 grey levels
  for (const DeformerComparison& d : r.deformers)
    if (d.error.empty()) return d.crossdissolve_ghosting_mid.value_or(0) >= 3;
  return false;
}

// The standing table: one row per metric, one column per deformer, the aggregate and the paired
// count "erbf better/worse of n".
void standing_table(std::ostringstream& md, const std::vector<Standing>& standings,
                    std::vector<std::string>& losses, const std::string& where) {
  md << "| metric |";
  for (const std::string& n : deformer_names()) md << " " << n << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < deformer_names().size(); ++i) md << "---:|";
  md << "\n";
  for (const Standing& s : standings) {
    md << "| " << s.metric << " |";
    for (const std::string& n : deformer_names()) {
      md << " " << fmt(s.value.at(n), s.value.at(n) < 0.01 && s.value.at(n) > 0 ? "%.5f" : "%.3f");
      if (auto it = s.paired.find(n); it != s.paired.end() && it->second[2] > 0) {
        md << " (" << it->second[0] << "/" << it->second[1] << "/" << it->second[2] << ")";
      }
      md << " |";
    }
    md << "\n";
  }
  md << "\nIn brackets: the pictures where `erbf` (ERBF + LOESS) is better / worse than that "
        "deformer / pictures with both figures.\n\n";
  // Losses, in words: the aggregate is worse, or erbf is worse on more pictures than better.
  for (const Standing& s : standings) {
    const double e = s.value.at("erbf");
    const bool lower = s.metric.find("lower") != std::string::npos;
    for (const std::string& n : deformer_names()) {
      if (n == "erbf") continue;
      const double o = s.value.at(n);
      const auto& p = s.paired.at(n);
      const bool aggregate_loss = std::isfinite(e) && std::isfinite(o) && (lower ? o < e : o > e);
      const bool paired_loss = p[1] > p[0];
      if (!aggregate_loss && !paired_loss) continue;
      std::ostringstream line;
      if (aggregate_loss) {
        line << "ERBF + LOESS loses to **" << n << "** on " << s.metric << " (" << where << "): "
             << fmt(e, "%.4g") << " vs " << fmt(o, "%.4g") << ", worse on " << p[1]
             << " and better on " << p[0] << " of " << p[2] << " pictures.";
      } else {
        // The aggregate is ERBF + LOESS's (or a tie), but most pictures go the other way.
        line << "ERBF + LOESS loses to **" << n << "** picture by picture on " << s.metric << " ("
             << where << "): worse on " << p[1] << " and better on " << p[0] << " of " << p[2]
             << " pictures, although its aggregate is " << (e == o ? "the same" : "better") << " ("
             << fmt(e, "%.4g") << " vs " << fmt(o, "%.4g") << ").";
      }
      losses.push_back(line.str());
    }
  }
}

std::string today() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}

// The faces section: evaluate_faces over faces/ and portraits/ (its own Markdown table).
std::string faces_section(const Settings& s) {
  std::ostringstream md;
  md << "Read by dlib on frames 0, 6 and 12 of `charanim animate PICTURE -o f.png --frames 24` "
        "(`tools/evaluate_faces`, independent of the pipeline's own landmarks).\n\n";
  for (const char* set : {"faces", "portraits"}) {
    md << "### " << set << "/\n\n"
       << run_program(quote(s.faces_tool) + " " + quote(s.data / set) + " 2>/dev/null") << "\n";
  }
  return md.str();
}

int evaluate(const Settings& s) {
  const auto start = std::chrono::steady_clock::now();
  std::ostringstream md, extraction_md, twopose_md, mirror_md, timing_md;
  std::vector<std::string> losses;

  // --- Extraction (evaluate_extraction's summary lines) -----------------------------------
  std::vector<double> extract_seconds;
  for (const char* set : {"masks", "composites"}) {
    std::vector<fs::path> files = every(pictures(s.data / set, s.only), s.extraction_every);
    extraction_md << "### " << set << "/ (" << files.size() << " pictures)\n\n```\n";
    double seconds = 0;
    std::vector<double> iou_auto, iou_peer;
    for (const fs::path& f : files) {
      // One picture at a time so that the subsample is exactly the listed one.
      const auto t0 = std::chrono::steady_clock::now();
      const std::string out = run_program(quote(s.extraction_tool) + " " + quote(s.data / set) +
                                          " --only " + quote(f.stem().string()) + " 2>&1");
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::istringstream lines(out);
      std::string line;
      while (std::getline(lines, line)) {
        std::istringstream fields(line);
        std::string name, size, a, p;
        fields >> name >> size >> a >> p;
        if (name != f.stem().string() && name != f.filename().string()) continue;
        extraction_md << line << "\n";
        try {
          iou_auto.push_back(std::stod(a));
          iou_peer.push_back(std::stod(p));
        } catch (const std::exception&) {  // a failed picture: no figures on its line
        }
      }
    }
    extraction_md << "```\n\nMean IoU over " << iou_auto.size() << " pictures: charanim (automatic) "
                  << fmt(mean(iou_auto)) << ", GrabCut given the true box " << fmt(mean(iou_peer))
                  << ".\n\n";
    extract_seconds.push_back(seconds);
    // The set's mean over the same pictures: one more run over the subsample's names.
    std::fprintf(stderr, "evaluate: extraction %s %.0f s\n", set, seconds);
  }

  // --- Two-pose ----------------------------------------------------------------------------
  std::vector<std::string> pairs;
  for (const auto& e : fs::directory_iterator(s.data / "twopose")) {
    const std::string f = e.path().filename().string();
    const std::string suffix = ".gt.flow.png";
    if (f.size() > suffix.size() && f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0) {
      const std::string n = f.substr(0, f.size() - suffix.size());
      if (s.only.empty() || n.find(s.only) != std::string::npos) pairs.push_back(n);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs = every(pairs, s.twopose_every);
  std::vector<Run> twopose_runs;
  const fs::path tp = s.data / "twopose";
  for (const std::string& n : pairs) {
    CompareOptions o;
    o.animate.second_pose = tp / (n + ".B.png");
    o.truth = tp / (n + ".gt.flow.png");
    o.truth_mask = tp / (n + ".A.mask.png");
    twopose_runs.push_back(run_compare(tp / (n + ".A.png"), o, "twopose/" + n));
  }
  twopose_md << "EPE (px, over A's true mask where the truth is valid) and reconstruction L1 "
                "(colours in [0, 1], over B's character) per pair; DIS = OpenCV DIS optical "
                "flow, preset MEDIUM, on the same pair (its L1: A backward-warped by the B → A "
                "flow).\n\n| pair | DIS EPE | DIS L1 |";
  for (const std::string& d : deformer_names()) twopose_md << " " << d << " EPE / L1 |";
  twopose_md << "\n|---|---:|---:|";
  for (std::size_t i = 0; i < deformer_names().size(); ++i) twopose_md << "---:|";
  twopose_md << "\n";
  std::vector<double> dis_epe, dis_l1;
  for (const Run& r : twopose_runs) {
    twopose_md << "| " << r.name.substr(8) << " |";
    if (!r.result) {
      twopose_md << " failed: " << r.error << " |\n";
      continue;
    }
    twopose_md << " " << fmt(r.result->dis_epe_px) << " | " << fmt(r.result->dis_reconstruction_l1)
               << " |";
    if (r.result->dis_epe_px) dis_epe.push_back(*r.result->dis_epe_px);
    if (r.result->dis_reconstruction_l1) dis_l1.push_back(*r.result->dis_reconstruction_l1);
    for (const std::string& name : deformer_names()) {
      const DeformerComparison* d = find(*r.result, name);
      twopose_md << " " << (d ? fmt(d->epe_px) + " / " + fmt(d->reconstruction_l1) : "failed") << " |";
    }
    twopose_md << "\n";
  }
  const std::vector<Standing> twopose_standings = {
      standing(twopose_runs, {"mean EPE px (lower is better)", g_epe, true}, true),
      standing(twopose_runs, {"mean reconstruction L1 (lower is better)", g_l1, true}, true)};
  twopose_md << "\n**Means over " << twopose_runs.size() << " pairs.** DIS: EPE "
             << fmt(mean(dis_epe)) << " px, L1 " << fmt(mean(dis_l1)) << ".\n\n";
  standing_table(twopose_md, twopose_standings, losses, "two-pose");
  {
    const double e = twopose_standings[0].value.at("erbf");
    if (std::isfinite(e) && !dis_epe.empty() && mean(dis_epe) < e) {
      losses.push_back("ERBF + LOESS loses to **OpenCV DIS** on mean EPE (two-pose): " + fmt(e, "%.4g") +
                       " vs " + fmt(mean(dis_epe), "%.4g") + " px.");
    }
    const double l = twopose_standings[1].value.at("erbf");
    if (std::isfinite(l) && !dis_l1.empty() && mean(dis_l1) < l) {
      losses.push_back("ERBF + LOESS loses to **OpenCV DIS** on mean reconstruction L1 (two-pose): " +
                       fmt(l, "%.4g") + " vs " + fmt(mean(dis_l1), "%.4g") + ".");
    }
  }

  // --- Mirror mode -------------------------------------------------------------------------
  std::vector<Run> mirror_runs;
  int mirror_total = 0;
  for (const char* set : {"portraits", "composites"}) {
    const std::vector<fs::path> all = pictures(s.data / set, s.only);
    mirror_total += static_cast<int>(all.size());
    for (const fs::path& f : every(all, s.mirror_every)) {
      mirror_runs.push_back(run_compare(f, CompareOptions{}, std::string(set) + "/" + f.filename().string()));
    }
  }
  mirror_md << "Ghosting ratio = ghosting_mid / crossdissolve_ghosting_mid at t = ½ (lower is "
               "better); per picture:\n\n| picture | part | cross-dissolve |";
  for (const std::string& d : deformer_names()) mirror_md << " " << d << " |";
  mirror_md << "\n|---|---|---:|";
  for (std::size_t i = 0; i < deformer_names().size(); ++i) mirror_md << "---:|";
  mirror_md << "\n";
  int mirror_failed = 0;
  for (const Run& r : mirror_runs) {
    mirror_md << "| " << r.name << " |";
    if (!r.result) {
      ++mirror_failed;
      mirror_md << " failed: " << r.error << " |\n";
      continue;
    }
    const DeformerComparison* first = nullptr;
    for (const DeformerComparison& d : r.result->deformers)
      if (d.error.empty() && !first) first = &d;
    mirror_md << " " << r.result->shared.part << " | "
              << (first ? fmt(first->crossdissolve_ghosting_mid, "%.2f") : "–") << " |";
    for (const std::string& name : deformer_names()) {
      const DeformerComparison* d = find(*r.result, name);
      std::string c = d ? fmt(d->ratio) : "failed";
      if (d && d->foldover_fraction.value_or(0) > 0) c += " F";
      if (d && d->temporal_jump.value_or(0) > 4) c += " J";
      mirror_md << " " << c << " |";
    }
    mirror_md << "\n";
  }
  mirror_md << "\nF: fold-over fraction > 0; J: temporal jump > 4.\n\n";
  const std::vector<Standing> mirror_standings = {
      standing(mirror_runs, {"median ghosting ratio, cross-dissolve ≥ 3 (lower is better)", g_ratio, true},
               false, meaningful_ratio),
      standing(mirror_runs, {"mean fold-over fraction (lower is better)", g_fold, true}, true),
      standing(mirror_runs, {"median temporal jump (lower is better)", g_jump, true}, false),
      standing(mirror_runs, {"median fit rms px, mean of both directions (lower is better)", g_rms, true},
               false),
      standing(mirror_runs, {"median fit + detail ms (lower is better)", g_ms, true}, false),
      standing(mirror_runs, {"median render ms per frame (lower is better)", g_render, true}, false)};
  int meaningful = 0;
  for (const Run& r : mirror_runs)
    if (r.result && meaningful_ratio(*r.result)) ++meaningful;
  mirror_md << "**Over " << mirror_runs.size() - mirror_failed << " pictures that ran** ("
            << mirror_failed << " failed in the shared stages; the ratio's median over the "
            << meaningful << " whose cross-dissolve ghosting is at least 3 grey levels):\n\n";
  standing_table(mirror_md, mirror_standings, losses, "mirror mode");

  // --- Timings -----------------------------------------------------------------------------
  std::vector<double> extract_ms, correspond_ms, total_s;
  for (const std::vector<Run>* runs : {&twopose_runs, &mirror_runs}) {
    for (const Run& r : *runs) {
      if (!r.result) continue;
      extract_ms.push_back(r.result->shared.timings_ms.extract);
      correspond_ms.push_back(r.result->shared.timings_ms.correspond);
      total_s.push_back(r.seconds);
    }
  }
  timing_md << "Medians over the " << total_s.size() << " compare runs above (two-pose and mirror), "
               "wall time on this shared 2-core machine: extract " << fmt(median(extract_ms), "%.0f")
            << " ms, correspond " << fmt(median(correspond_ms), "%.0f")
            << " ms, whole compare run (7 deformers, " << CompareOptions{}.sequence_frames
            << " rendered frames each) " << fmt(median(total_s), "%.1f")
            << " s. Fit + detail and render per deformer are in the mirror-mode table. "
               "Extraction tool runs: masks/ " << fmt(extract_seconds[0], "%.0f") << " s, composites/ "
            << fmt(extract_seconds[1], "%.0f") << " s (charanim and the GrabCut peer).\n";

  const double minutes =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 60;
  md << "# charanim evaluation\n\n"
     << "Made by `scripts/evaluate.sh` (tools/evaluate.cpp) on " << today() << " from commit `"
     << s.commit << "` (" << s.build << "), over `../shared/data`, in " << fmt(minutes, "%.1f")
     << " minutes. Every figure is defined in `../shared/METRICS.md`. `erbf` is the paper's method "
        "(ERBF fit + LOESS detail); every deformer gets the same key poses and anchors "
        "(`charanim compare`), the LOESS detail field and the fold repair; `erbf (no detail)` is "
        "the ablation without LOESS.\n\n";
  md << "Subsampling (every N-th picture by name, to keep the run under ~25 minutes on 2 shared "
        "cores): extraction every " << s.extraction_every << ", two-pose every " << s.twopose_every
     << ", mirror mode every " << s.mirror_every << " (" << mirror_runs.size() << " of "
     << mirror_total << " pictures).\n\n";
  md << "## Where ERBF + LOESS loses\n\n";
  if (losses.empty()) {
    md << "Nowhere in this run: it is at least as good as every other deformer on every metric.\n\n";
  } else {
    for (const std::string& l : losses) md << "- " << l << "\n";
    md << "\n";
  }
  md << "## Extraction IoU\n\nPer picture: size, IoU of the automatic matte, IoU of the GrabCut "
        "peer given the true box, their times (ms) and ratio (`tools/evaluate_extraction`).\n\n"
     << extraction_md.str();
  md << "## Two-pose: EPE and reconstruction L1 beside DIS\n\n" << twopose_md.str();
  md << "## Mirror mode: portraits/ and composites/\n\n" << mirror_md.str();
  if (!s.faces_tool.empty()) md << "## Faces: faces/ and portraits/\n\n" << faces_section(s);
  md << "## Stage timings\n\n" << timing_md.str();
  write_file_atomic(s.output, md.str());
  std::fprintf(stderr, "evaluate: wrote %s in %.1f min\n", s.output.string().c_str(), minutes);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  Settings s;
  auto number = [](const char* v) {
    const int n = std::atoi(v);
    if (n < 1) throw Error(ErrorCode::usage, std::string("a subsampling step must be ≥ 1, got ") + v);
    return n;
  };
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const bool more = i + 1 < argc;
      if (a == "-o" && more) s.output = argv[++i];
      else if (a == "--extraction-tool" && more) s.extraction_tool = argv[++i];
      else if (a == "--faces-tool" && more) s.faces_tool = argv[++i];
      else if (a == "--commit" && more) s.commit = argv[++i];
      else if (a == "--build" && more) s.build = argv[++i];
      else if (a == "--mirror-every" && more) s.mirror_every = number(argv[++i]);
      else if (a == "--twopose-every" && more) s.twopose_every = number(argv[++i]);
      else if (a == "--extraction-every" && more) s.extraction_every = number(argv[++i]);
      else if (a == "--only" && more) s.only = argv[++i];
      else if (!a.empty() && a[0] != '-') s.data = a;
      else throw Error(ErrorCode::usage, "unknown argument '" + a + "'");
    }
    if (s.data.empty() || s.output.empty() || s.extraction_tool.empty()) {
      throw Error(ErrorCode::usage,
                  "usage: evaluate DATA_DIR -o REPORT.md --extraction-tool PATH [--faces-tool PATH] [--commit HASH] "
                  "[--build TEXT] [--mirror-every N] [--twopose-every N] [--extraction-every N] "
                  "[--only SUBSTRING]");
    }
    return evaluate(s);
  } catch (const Error& e) {
    std::fprintf(stderr, "evaluate: %s\n", e.what());
    return e.exit_code();
  }
}
