#include "sim/montecarlo/campaign.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "core/config.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/output.h"
#include "core/rng.h"
#include "nav/nav_filter.h"
#include "sim/dispersion.h"
#include "sim/montecarlo/statistics.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace trnsim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = std::chrono::steady_clock;

nlohmann::json Num(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

nlohmann::json StatsJson(const SampleStats& s) {
  return {{"count", s.count},  {"mean", Num(s.mean)}, {"sigma", Num(s.sigma)}, {"min", Num(s.min)},
          {"p50", Num(s.p50)}, {"p99", Num(s.p99)},   {"max", Num(s.max)}};
}

std::string Cell(double x) { return std::isfinite(x) ? FormatDouble(x) : std::string(); }

std::string ReadFileOrEmpty(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) return {};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json ReadJson(const std::filesystem::path& p) {
  const std::string text = ReadTextFile(p);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(p, std::string("malformed JSON: ") + e.what());
  }
}

double JsonNum(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : kNaN; }

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--:--";
  const long t = std::lround(s);
  return fmt::format("{:02d}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60);
}

// The progress bar on stderr: a redrawn line on a terminal, a line per run
// otherwise.
class ProgressBar {
 public:
  ProgressBar(bool enabled, int total, int skipped)
      : enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0), total_(total), skipped_(skipped) {
    start_ = Clock::now();
    if (enabled_) Draw();
  }
  void Update(int flown, int failed) {
    flown_ = flown;
    failed_ = failed;
    if (enabled_) Draw();
  }
  void Finish() {
    if (enabled_ && tty_) std::fputs("\n", stderr);
  }

 private:
  void Draw() {
    const int done = skipped_ + flown_;
    const int width = 30;
    const int filled = total_ > 0 ? width * done / total_ : width;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const int left = total_ - done;
    const double eta = flown_ > 0 ? elapsed / flown_ * left : kNaN;
    const std::string line = fmt::format(
        "[mc] [{}{}] {}/{} runs ({} resumed), {} failed, elapsed {}, ETA {}",
        std::string(static_cast<size_t>(filled), '#'),
        std::string(static_cast<size_t>(width - filled), '.'), done, total_, skipped_, failed_,
        FormatDuration(elapsed), left == 0 ? FormatDuration(0) : FormatDuration(eta));
    std::fputs(((tty_ ? "\r" : "") + line + (tty_ ? "" : "\n")).c_str(), stderr);
    std::fflush(stderr);
  }
  bool enabled_;
  bool tty_;
  int total_;
  int skipped_;
  int flown_ = 0;
  int failed_ = 0;
  Clock::time_point start_;
};

std::string ScenarioHash(const std::string& text) { return fmt::format("{:016x}", Fnv1a64(text)); }

// How one worker ended.
struct WorkerExit {
  bool exited = false;
  int code = -1;
  int signal = 0;
};

// Forks and execs the worker with stdout and stderr into `log`. The child
// dies with the thread that started it (PR_SET_PDEATHSIG), so a killed
// campaign leaves no run behind.
WorkerExit SpawnWorker(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // The run's environment: this process's, with TRNSIM_THREADS=1 (core/threads.h):
  // the pool is the parallelism of a campaign.
  static const char kThreads[] = "TRNSIM_THREADS=1";
  std::vector<char*> envp;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "TRNSIM_THREADS=", 15) != 0) envp.push_back(*e);
  }
  envp.push_back(const_cast<char*>(kThreads));
  envp.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed for a Monte Carlo run");
  if (pid == 0) {
    // Async-signal-safe calls only between fork and exec.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waitpid failed for a Monte Carlo run");
  }
  WorkerExit e;
  if (WIFEXITED(status)) {
    e.exited = true;
    e.code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    e.signal = WTERMSIG(status);
  }
  return e;
}

std::string LastLines(const std::string& text, int n) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string l;
  while (std::getline(ss, l)) {
    if (!l.empty()) lines.push_back(l);
  }
  std::string out;
  for (size_t i = lines.size() > static_cast<size_t>(n) ? lines.size() - n : 0; i < lines.size();
       ++i) {
    out += (out.empty() ? "" : "\n") + lines[i];
  }
  return out;
}

// The campaign's record (campaign.json): the same for every shard and rank.
nlohmann::json CampaignJson(const ConfigNode& root, const std::string& scenario_text,
                            const std::vector<Dispersion>& dispersions, int runs) {
  uint64_t seed = 1;
  root.Read("seed", &seed);
  std::string name = "scenario";
  root.Read("name", &name);
  nlohmann::json keys = nlohmann::json::array();
  for (const Dispersion& d : dispersions) keys.push_back(d.key);
  return {{"scenario", name},
          {"scenario_hash", ScenarioHash(scenario_text)},
          {"seed", seed},
          {"runs", runs},
          {"dispersions", keys}};
}

}  // namespace

std::string CampaignRunName(int index) { return fmt::format("run_{:05d}", index); }

CampaignShareResult RunCampaignShare(const CampaignOptions& o) {
  if (o.runs < 1) throw ConfigError("", 0, "runs", "expected at least one run");
  if (o.threads < 1) throw ConfigError("", 0, "threads", "expected at least one thread");
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count) {
    throw ConfigError("", 0, "shard", "expected k/K with 1 <= k <= K");
  }
  const std::filesystem::path scenario = std::filesystem::absolute(o.scenario);
  const ConfigNode root = ConfigNode::LoadFile(scenario);
  const std::vector<Dispersion> dispersions = LoadDispersions(root);
  {
    // Every key must reach the scenario loader and pass it (run 0's draws).
    const ConfigNode tree = ApplyDispersions(root, dispersions, 0);
    (void)LoadScenario(tree);
  }
  const nlohmann::json campaign = CampaignJson(root, ReadTextFile(scenario), dispersions, o.runs);
  const std::filesystem::path runs_dir = o.out / "runs";
  std::filesystem::create_directories(runs_dir);
  const std::filesystem::path campaign_path = o.out / "campaign.json";
  if (std::filesystem::exists(campaign_path)) {
    const nlohmann::json existing = ReadJson(campaign_path);
    if (existing != campaign) {
      throw ConfigError(
          campaign_path.string(), 0, "out",
          "this folder holds another campaign (a different scenario, seed, run count or "
          "dispersions); use a new --out");
    }
  } else if (o.rank == 0) {
    // Shards of a job array may start at once on the same folder: each writes
    // its own temporary file (the contents are the same) and renames it.
    std::filesystem::path tmp = campaign_path;
    tmp += fmt::format(".{}.partial", getpid());
    {
      std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
      f << campaign.dump(2) << "\n";
      if (!f) throw DataError(tmp, "cannot write the campaign record");
    }
    std::filesystem::rename(tmp, campaign_path);
  }

  // This process' share: shard, then rank.
  std::vector<int> share;
  {
    int j = 0;
    for (int i = 0; i < o.runs; ++i) {
      if (i % o.shard_count != o.shard_index) continue;
      if (j++ % o.ranks == o.rank) share.push_back(i);
    }
  }
  CampaignShareResult result;
  result.runs_here = static_cast<int>(share.size());
  std::vector<int> todo;
  for (int i : share) {
    const std::filesystem::path final_dir = runs_dir / CampaignRunName(i);
    std::filesystem::path partial = final_dir;
    partial += ".partial";
    std::filesystem::remove_all(partial);  // left by a killed campaign
    if (std::filesystem::is_directory(final_dir)) {
      ++result.skipped;
    } else {
      todo.push_back(i);
    }
  }

  ProgressBar bar(o.progress, result.runs_here, result.skipped);
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::string error;  // the first run the loaders rejected (under mutex)
  const auto work = [&] {
    while (!stop) {
      const size_t k = next++;
      if (k >= todo.size()) return;
      const int i = todo[k];
      const std::filesystem::path final_dir = runs_dir / CampaignRunName(i);
      std::filesystem::path partial = final_dir;
      partial += ".partial";
      std::filesystem::create_directories(partial);
      const std::vector<std::string> args = {
          o.worker.string(), "--log-level",     "warn",  "mc-worker",     scenario.string(),
          "--run",           std::to_string(i), "--out", partial.string()};
      const WorkerExit e = SpawnWorker(args, partial / "worker.log");
      const bool has_summary = std::filesystem::exists(partial / "summary.json");
      // exit 0: a flight (any outcome); exit 2 with a summary: gates the
      // targeter cannot meet (outcome targeting_failed). Both are results.
      const bool result_ok = e.exited && (e.code == 0 || (e.code == 2 && has_summary));
      std::string outcome;
      if (result_ok) {
        try {
          outcome = ReadJson(partial / "summary.json").value("outcome", "");
        } catch (const DataError&) {
          outcome.clear();
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (!result_ok) {
        if (error.empty()) {
          const std::string log = LastLines(ReadFileOrEmpty(partial / "worker.log"), 3);
          error = fmt::format(
              "run {} failed ({}): {}", i,
              e.exited ? fmt::format("exit code {}", e.code) : fmt::format("signal {}", e.signal),
              log.empty() ? "no message" : log);
        }
        stop = true;
        continue;
      }
      std::filesystem::rename(partial, final_dir);
      ++result.flown;
      if (outcome != "landed") ++result.failed;
      bar.Update(result.flown, result.failed);
    }
  };
  std::vector<std::thread> pool;
  const int threads = std::min<int>(o.threads, std::max<int>(1, static_cast<int>(todo.size())));
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  bar.Finish();
  if (!error.empty()) {
    throw ConfigError(scenario.string(), 0, "dispersions",
                      error +
                          " (the run's folder is kept as .partial; fix the scenario and run "
                          "the campaign again to resume)");
  }
  return result;
}

std::vector<int> FindMissingRuns(const std::filesystem::path& dir) {
  const nlohmann::json campaign = ReadJson(dir / "campaign.json");
  const int runs = campaign.at("runs").get<int>();
  std::vector<int> missing;
  for (int i = 0; i < runs; ++i) {
    if (!std::filesystem::is_directory(dir / "runs" / CampaignRunName(i))) missing.push_back(i);
  }
  return missing;
}

void GatherShardRuns(const std::filesystem::path& dir,
                     const std::vector<std::filesystem::path>& from) {
  const nlohmann::json campaign = ReadJson(dir / "campaign.json");
  std::filesystem::create_directories(dir / "runs");
  for (const auto& f : from) {
    const nlohmann::json other = ReadJson(f / "campaign.json");
    if (other != campaign) {
      throw DataError(f,
                      "holds another campaign than " + dir.string() + " (campaign.json differs)");
    }
    if (!std::filesystem::is_directory(f / "runs")) continue;
    for (const auto& entry : std::filesystem::directory_iterator(f / "runs")) {
      const std::string name = entry.path().filename().string();
      if (!entry.is_directory() || name.rfind("run_", 0) != 0 ||
          name.find(".partial") != std::string::npos) {
        continue;
      }
      const std::filesystem::path target = dir / "runs" / name;
      if (std::filesystem::exists(target)) continue;
      std::filesystem::path tmp = target;
      tmp += ".partial";
      std::filesystem::remove_all(tmp);
      std::filesystem::copy(entry.path(), tmp, std::filesystem::copy_options::recursive);
      std::filesystem::rename(tmp, target);
    }
  }
}

void AggregateCampaign(const std::filesystem::path& dir) {
  const nlohmann::json campaign = ReadJson(dir / "campaign.json");
  const std::vector<int> missing = FindMissingRuns(dir);
  if (!missing.empty()) {
    std::string list;
    for (size_t k = 0; k < std::min<size_t>(missing.size(), 8); ++k) {
      list += (k ? ", " : "") + std::to_string(missing[k]);
    }
    if (missing.size() > 8) list += ", ...";
    throw DataError(dir, fmt::format("{} of {} runs are missing ({}); run the missing shards or "
                                     "resume the campaign first",
                                     missing.size(), campaign.at("runs").get<int>(), list));
  }
  const int runs = campaign.at("runs").get<int>();
  const uint64_t seed = campaign.at("seed").get<uint64_t>();
  std::vector<std::string> keys;
  for (const auto& k : campaign.at("dispersions")) keys.push_back(k.get<std::string>());

  std::string csv =
      "run,seed,outcome,touchdown_e_m,touchdown_n_m,position_error_m,vertical_speed_mps,"
      "horizontal_speed_mps,propellant_used_kg,nav_nees_mean,nav_position_error_m,"
      "nav_velocity_error_mps,baseline_nav_nees_mean,baseline_nav_position_error_m,"
      "baseline_nav_velocity_error_mps";
  for (const auto& k : keys) csv += "," + k;
  csv += "\n";
  std::map<std::string, int> outcomes;
  std::vector<Eigen::Vector2d> points;
  std::vector<double> errors, vspeed, hspeed, used_landed, remaining_landed, nees;
  // The navigation estimate's error at the end of the flight (summary.json's
  // nav block) and the same of the baseline estimator beside it.
  struct NavTally {
    std::string estimator;
    std::vector<double> nees, position_m, velocity_mps;
    // NIS per update type pooled over the runs: sum of NIS, updates, degrees of freedom.
    struct Pool {
      double nis = 0.0;
      double count = 0.0;
      double dof = 0.0;
    };
    std::map<std::string, Pool> nis;
  } flying_nav, baseline_nav;
  std::vector<std::vector<double>> drawn(keys.size());
  // Hazard detection (runs whose summary has an `hda` block).
  struct HdaTally {
    int runs = 0, ok = 0, truly_safe = 0, ok_truly_safe = 0, fnr_above_1pct = 0;
    int64_t tp = 0, fn = 0, fp = 0, tn = 0;
    std::vector<double> fnr, fpr;
    std::vector<int> unsafe_runs;
  } hda;
  for (int i = 0; i < runs; ++i) {
    const std::filesystem::path rd = dir / "runs" / CampaignRunName(i);
    const nlohmann::json s = ReadJson(rd / "summary.json");
    const std::string outcome = s.value("outcome", "unknown");
    ++outcomes[outcome];
    double e = kNaN, n = kNaN, err = kNaN, vz = kNaN, vh = kNaN;
    if (s.contains("touchdown") && s["touchdown"].is_object()) {
      const auto& td = s["touchdown"];
      e = JsonNum(td.at("position_L_m").at(0));
      n = JsonNum(td.at("position_L_m").at(1));
      err = JsonNum(td.at("position_error_m"));
      vz = JsonNum(td.at("vertical_speed_mps"));
      vh = JsonNum(td.at("horizontal_speed_mps"));
      points.emplace_back(e, n);
      errors.push_back(err);
      vspeed.push_back(vz);
      hspeed.push_back(vh);
    }
    const double used = s.contains("propellant_used_kg") ? JsonNum(s["propellant_used_kg"]) : kNaN;
    if (outcome == "landed") {
      used_landed.push_back(used);
      remaining_landed.push_back(JsonNum(s.value("propellant_remaining_kg", nlohmann::json())));
    }
    // A run's mean NEES: the run's own, over the full 6 x 6 covariance of
    // every estimate (summary.json nav.nees_mean); for a record without it,
    // from the recorded 3-sigma of nav/estimate.csv (its diagonal only).
    auto run_nees = [](const nlohmann::json& nav, const std::filesystem::path& csv) {
      if (nav.is_object() && nav.contains("nees_mean") && nav["nees_mean"].is_number()) {
        return JsonNum(nav["nees_mean"]);
      }
      return std::filesystem::exists(csv) ? CalcMeanNees(csv) : kNaN;
    };
    const double nees_mean =
        run_nees(s.value("nav", nlohmann::json()), rd / "nav" / "estimate.csv");
    if (std::isfinite(nees_mean)) nees.push_back(nees_mean);
    if (s.contains("hda") && s["hda"].is_object()) {
      const nlohmann::json& h = s["hda"];
      ++hda.runs;
      const bool ok = h.value("status", "") == "ok";
      const bool safe = h.value("site_truly_safe", false);
      hda.ok += ok ? 1 : 0;
      hda.truly_safe += safe ? 1 : 0;
      hda.ok_truly_safe += ok && safe ? 1 : 0;
      if (ok && !safe) hda.unsafe_runs.push_back(i);
      if (h.contains("false_negative_rate")) {
        const double fnr = JsonNum(h["false_negative_rate"]);
        hda.fnr.push_back(fnr);
        hda.fnr_above_1pct += fnr > 0.01 ? 1 : 0;
        hda.fpr.push_back(JsonNum(h.value("false_positive_rate", nlohmann::json())));
      }
      if (h.contains("cells")) {
        const nlohmann::json& c = h["cells"];
        hda.tp += c.value("true_positive", int64_t{0});
        hda.fn += c.value("false_negative", int64_t{0});
        hda.fp += c.value("false_positive", int64_t{0});
        hda.tn += c.value("true_negative", int64_t{0});
      }
    }
    // End-of-flight estimate errors: touchdown_* when the run touched down, else final_*.
    auto nav_errors = [](const nlohmann::json& nav, NavTally* tally) {
      const auto pick = [&](const char* a, const char* b) {
        return nav.contains(a) ? JsonNum(nav[a]) : JsonNum(nav.value(b, nlohmann::json()));
      };
      const double dp = pick("touchdown_position_error_m", "final_position_error_m");
      const double dv = pick("touchdown_velocity_error_mps", "final_velocity_error_mps");
      tally->estimator = nav.value("estimator", "");
      if (nav.contains("nis") && nav["nis"].is_object()) {
        for (const auto& [type, n] : nav["nis"].items()) {
          const double count = JsonNum(n.value("count", nlohmann::json()));
          const double mean = JsonNum(n.value("mean", nlohmann::json()));
          const double dof = JsonNum(n.value("dof_per_update", nlohmann::json()));
          if (!(count > 0) || !std::isfinite(mean) || !std::isfinite(dof)) continue;
          NavTally::Pool& p = tally->nis[type];
          p.nis += count * mean;
          p.count += count;
          p.dof += count * dof;
        }
      }
      if (std::isfinite(dp)) tally->position_m.push_back(dp);
      if (std::isfinite(dv)) tally->velocity_mps.push_back(dv);
      return std::pair{dp, dv};
    };
    double nav_dp = kNaN, nav_dv = kNaN, base_dp = kNaN, base_dv = kNaN, base_nees = kNaN;
    if (s.contains("nav") && s["nav"].is_object()) {
      std::tie(nav_dp, nav_dv) = nav_errors(s["nav"], &flying_nav);
      if (std::isfinite(nees_mean)) flying_nav.nees.push_back(nees_mean);
      if (s["nav"].contains("baseline") && s["nav"]["baseline"].is_object()) {
        std::tie(base_dp, base_dv) = nav_errors(s["nav"]["baseline"], &baseline_nav);
        base_nees = run_nees(s["nav"]["baseline"], rd / "nav" / "baseline_estimate.csv");
        if (std::isfinite(base_nees)) baseline_nav.nees.push_back(base_nees);
      }
    }
    std::string row = fmt::format("{},{},{}", i, seed, outcome);
    for (double x :
         {e, n, err, vz, vh, used, nees_mean, nav_dp, nav_dv, base_nees, base_dp, base_dv}) {
      row += "," + Cell(x);
    }
    nlohmann::json values = nlohmann::json::object();
    if (std::filesystem::exists(rd / "dispersions.json")) {
      values = ReadJson(rd / "dispersions.json").value("values", nlohmann::json::object());
    }
    for (size_t k = 0; k < keys.size(); ++k) {
      const nlohmann::json v = values.value(keys[k], nlohmann::json());
      if (v.is_number()) {
        row += "," + Cell(v.get<double>());
        drawn[k].push_back(v.get<double>());
      } else if (v.is_string()) {
        row += "," + v.get<std::string>();
      } else {
        row += ",";
      }
    }
    csv += row + "\n";
  }
  WriteFileAtomically(dir / "runs.csv", csv);

  nlohmann::json j;
  j["scenario"] = campaign.at("scenario");
  j["seed"] = seed;
  j["runs"] = runs;
  j["outcomes"] = outcomes;
  const int landed = outcomes.count("landed") ? outcomes["landed"] : 0;
  j["landed"] = landed;
  j["landed_fraction"] = static_cast<double>(landed) / runs;
  const ErrorEllipse el = CalcErrorEllipse(points, 3.0);
  j["landing_error"] = {
      {"note",
       "touchdown points (every run that reached the surface) in the landing frame, metres from "
       "the site; the 3-sigma ellipse has semi-axes 3 sqrt(eigenvalues of the sample covariance) "
       "and its major axis at angle_deg from east towards north"},
      {"position_error_m", StatsJson(CalcSampleStats(errors))},
      {"east_m", StatsJson(CalcSampleStats([&] {
         std::vector<double> v;
         for (const auto& p : points) v.push_back(p.x());
         return v;
       }()))},
      {"north_m", StatsJson(CalcSampleStats([&] {
         std::vector<double> v;
         for (const auto& p : points) v.push_back(p.y());
         return v;
       }()))},
      {"ellipse_3sigma",
       {{"center_e_m", Num(el.mean.x())},
        {"center_n_m", Num(el.mean.y())},
        {"semi_major_m", Num(el.semi_major_m)},
        {"semi_minor_m", Num(el.semi_minor_m)},
        {"angle_deg", Num(el.angle_deg)},
        {"covariance_m2",
         {{Num(el.covariance(0, 0)), Num(el.covariance(0, 1))},
          {Num(el.covariance(1, 0)), Num(el.covariance(1, 1))}}}}}};
  j["touchdown_velocity"] = {{"vertical_mps", StatsJson(CalcSampleStats(vspeed))},
                             {"horizontal_mps", StatsJson(CalcSampleStats(hspeed))}};
  const SampleStats margin = CalcSampleStats(remaining_landed);
  j["propellant"] = {{"note", "landed runs; margin: propellant remaining at touchdown"},
                     {"used_kg", StatsJson(CalcSampleStats(used_landed))},
                     {"margin_kg", StatsJson(margin)},
                     {"margin_p1_kg", Num(CalcPercentile(remaining_landed, 1.0))}};
  if (nees.empty()) {
    j["nees"] = {{"runs", 0},
                 {"note",
                  "no run has a navigation covariance (perfect navigation: zero covariance, NEES "
                  "undefined; nav_nees_mean is empty in runs.csv)"}};
  } else {
    const SampleStats ns = CalcSampleStats(nees);
    const NeesBand band = CalcNeesBand(static_cast<int>(nees.size()), 6, 0.95);
    j["nees"] = {{"runs", ns.count},
                 {"dim", 6},
                 {"mean", Num(ns.mean)},
                 {"per_run", StatsJson(ns)},
                 {"band_95", {Num(band.lo), Num(band.hi)}},
                 {"consistent", ns.mean >= band.lo && ns.mean <= band.hi},
                 {"note",
                  "per-run mean NEES over the 6 position and velocity states with their full "
                  "covariance (summary.json nav.nees_mean; for a run without it, the diagonal "
                  "of the recorded 3-sigma); runs * mean ~ chi-square(runs * 6)"}};
  }
  // The estimators side by side: the flying one and its baseline (nav.baseline).
  auto nav_json = [&](const NavTally& t) {
    nlohmann::json n = {{"estimator", t.estimator},
                        {"position_error_m", StatsJson(CalcSampleStats(t.position_m))},
                        {"velocity_error_mps", StatsJson(CalcSampleStats(t.velocity_mps))}};
    nlohmann::json nis = nlohmann::json::object();
    for (const auto& [type, p] : t.nis) {
      const int dof = static_cast<int>(std::min(p.dof, 1.0e9));
      const double lo = CalcChiSquareQuantile(dof, 0.025) / p.count;
      const double hi = CalcChiSquareQuantile(dof, 0.975) / p.count;
      const double mean = p.nis / p.count;
      nis[type] = {{"updates", static_cast<int64_t>(p.count)},
                   {"dof_per_update", Num(p.dof / p.count)},
                   {"mean", Num(mean)},
                   {"band_95", {Num(lo), Num(hi)}},
                   {"in_band", mean >= lo && mean <= hi}};
    }
    n["nis"] = nis;
    if (!t.nees.empty()) {
      const SampleStats ns = CalcSampleStats(t.nees);
      const NeesBand band = CalcNeesBand(static_cast<int>(t.nees.size()), 6, 0.95);
      n["nees"] = {{"runs", ns.count},
                   {"mean", Num(ns.mean)},
                   {"band_95", {Num(band.lo), Num(band.hi)}},
                   {"consistent", ns.mean >= band.lo && ns.mean <= band.hi}};
    }
    return n;
  };
  if (!flying_nav.position_m.empty() || !flying_nav.velocity_mps.empty()) {
    j["nav"] = nav_json(flying_nav);
    j["nav"]["note"] =
        "the estimate's error at the end of the flight (touchdown, or the last estimate), "
        "estimate minus truth; nis: accepted updates of every run pooled per type, "
        "sum of NIS ~ chi-square(sum of dimensions); baseline: the second estimator fed the "
        "same measurements (nav.baseline), which does not fly";
    if (!baseline_nav.position_m.empty()) j["nav"]["baseline"] = nav_json(baseline_nav);
  }
  if (hda.runs > 0) {
    auto ratio = [](double a, double b) { return b > 0 ? Num(a / b) : nlohmann::json(nullptr); };
    j["hda"] = {
        {"runs", hda.runs},
        {"ok", hda.ok},
        {"failed", hda.runs - hda.ok},
        {"site_truly_safe", hda.truly_safe},
        {"site_truly_safe_fraction", ratio(hda.truly_safe, hda.runs)},
        {"ok_site_truly_safe_fraction", ratio(hda.ok_truly_safe, hda.ok)},
        {"ok_runs_with_an_unsafe_site", hda.unsafe_runs},
        {"false_negative_rate",
         {{"pooled", ratio(static_cast<double>(hda.fn), static_cast<double>(hda.fn + hda.tp))},
          {"per_run", StatsJson(CalcSampleStats(hda.fnr))},
          {"runs_above_1pct", hda.fnr_above_1pct}}},
        {"false_positive_rate",
         {{"pooled", ratio(static_cast<double>(hda.fp), static_cast<double>(hda.fp + hda.tn))},
          {"per_run", StatsJson(CalcSampleStats(hda.fpr))}}},
        {"note",
         "runs with an hda block; a failed map keeps the target and counts as not truly safe; "
         "pooled rates over every scored cell of every run (false negatives / true hazards, "
         "false positives / truly safe cells)"}};
  }
  nlohmann::json dj = nlohmann::json::object();
  for (size_t k = 0; k < keys.size(); ++k) dj[keys[k]] = StatsJson(CalcSampleStats(drawn[k]));
  j["dispersions"] = dj;
  WriteFileAtomically(dir / "mc_summary.json", j.dump(2) + "\n");
}

void RunCampaignWorker(const std::filesystem::path& scenario, int run_index,
                       const std::filesystem::path& out_dir) {
  const ConfigNode root = ConfigNode::LoadFile(scenario);
  const std::vector<Dispersion> dispersions = LoadDispersions(root);
  std::vector<DrawnValue> drawn;
  const ConfigNode tree =
      ApplyDispersions(root, dispersions, static_cast<uint64_t>(run_index), &drawn);
  const ScenarioConfig sc = LoadScenario(tree);
  nlohmann::json values = nlohmann::json::object();
  for (const DrawnValue& v : drawn) {
    values[v.key] = std::isfinite(v.value) ? nlohmann::json(v.value) : nlohmann::json(v.text);
  }
  std::filesystem::create_directories(out_dir);
  WriteFileAtomically(
      out_dir / "dispersions.json",
      nlohmann::json{{"run", run_index}, {"seed", sc.seed}, {"values", values}}.dump(2) + "\n");
  RunOptions ro;
  ro.progress_period_s = 0.0;
  RunScenario(sc, out_dir, ro);
}

}  // namespace trnsim
