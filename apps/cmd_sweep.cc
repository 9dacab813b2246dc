// safeqp sweep SWEEP.yaml -o OUT.h5 [--set PATH=VALUE]... [-j N] [--shard K/N]
//              [--csv FILE] [--traces DIR] [--decimate K] [--quiet]
// safeqp merge SHARD.h5... -o OUT.h5 [--csv FILE]
//
// sweep: runs every point of the sweep (core/sweep.h) once per filter, in
// parallel, and writes the results table of io/results_table.h. Each finished
// run is appended to OUT.h5.journal at once; a rerun of the same command
// resumes from it, and a finished OUT.h5 of the same sweep is never
// recomputed. Runs are independent (own scenario load, own seed), so the table
// is the same for any -j and any completion order. Exit code 0 when every run
// completed, 1 when some did not (their status and message are in the table),
// 2 for bad input.
// merge: combines the shard files of one sweep into the table a single run
// produces (rows sorted by run index); shards of different sweeps are refused.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "actions.h"
#include "commands.h"
#include "common.h"
#include "safeqp/core/sweep.h"
#include "safeqp/core/thread_pool.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/output_guard.h"
#include "safeqp/io/results_table.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/sweep_loader.h"
#include "safeqp/io/trace_writer.h"
#include "sweep_command.h"

namespace safeqp::app {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSweepSignal(int) { g_stop.store(true); }
/// Set when a --traces file could not be written (reported once, exit 1).
std::atomic<bool> g_trace_failed{false};

bool ParseShard(const std::string& s, Shard* out, std::string* error) {
  if (s.empty()) return true;
  int k = 0, n = 0;
  char tail = 0;
  if (std::sscanf(s.c_str(), "%d/%d%c", &k, &n, &tail) != 2 || n < 1 || k < 1 || k > n) {
    *error =
        "--shard " + s + ": expected K/N with 1 <= K <= N (e.g. 1/4 for the first of four parts)";
    return false;
  }
  out->k = k;
  out->n = n;
  return true;
}

/// The sweep's identity: its text, its base scenario's text and the text of
/// every actuation model file its scenarios read (from the base, or from an
/// axis on an `actuation` path or a whole agent), so that a re-identified model
/// is never mixed into a finished or resumed sweep. Points are loaded once per
/// distinct combination of those overrides (once when there is none).
std::uint64_t SweepIdentity(const SweepSpec& spec) {
  const std::vector<std::string> paths = spec.ParameterPaths();
  std::vector<std::size_t> model_columns;
  std::size_t axis_columns = 0;  // Random columns follow; they are numbers, never files.
  for (const SweepAxis& a : spec.axes) axis_columns += a.paths.size();
  for (std::size_t c = 0; c < axis_columns && c < paths.size(); ++c) {
    // Any path that can change which model file an agent reads: `...actuation...`
    // (the model path, the type, the whole mapping; not its numeric uncertainty)
    // or a whole agent / agent list.
    const std::string& q = paths[c];
    const bool whole_agent = q.rfind("agents", 0) == 0 && q.find('.') == std::string::npos;
    const bool actuation =
        q.find("actuation") != std::string::npos && q.find("uncertainty") == std::string::npos;
    if (actuation || whole_agent) model_columns.push_back(c);
  }
  const long points = model_columns.empty() ? std::min(1L, spec.NumPoints()) : spec.NumPoints();
  std::set<std::string> seen, files;
  for (long p = 0; p < points; ++p) {
    const std::vector<std::string> overrides = spec.Overrides(p);
    std::string key;
    for (std::size_t c : model_columns) key += overrides[c] + "\n";
    if (!seen.insert(key).second) continue;
    const LoadResult r = LoadScenarioFile(spec.base_path, spec.ScenarioOverrides(p));
    for (const AgentSpec& a : r.scenario.agents) {
      if (!a.actuation.model_file.empty()) files.insert(a.actuation.model_file);
    }
  }
  std::uint64_t h = spec.Fingerprint();
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    h = Fnv1a(text.str(),
              h);  // Contents only (the tree may move); unreadable: empty, its runs fail.
  }
  return h;
}

std::string Hex(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

bool FileExists(const std::string& p) { return ::access(p.c_str(), F_OK) == 0; }

std::string ReadAll(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Runs one sweep run; never throws.
RunRecord ExecuteRun(const SweepSpec& spec, const std::vector<std::string>& filters, long run,
                     const SweepOptions& opt) {
  RunRecord rec;
  rec.run = run;
  rec.point = run / static_cast<long>(filters.size());
  rec.filter = static_cast<int>(run % static_cast<long>(filters.size()));
  rec.seed = PointSeed(spec.seed, rec.point);
  std::vector<std::string> sets = spec.Overrides(rec.point);
  for (const std::string& s : sets) rec.params.push_back(s.substr(s.find('=') + 1));
  sets.insert(sets.begin(), spec.base_sets.begin(), spec.base_sets.end());
  sets.push_back("simulation.seed=" + std::to_string(rec.seed));
  LoadResult loaded = LoadScenarioFile(spec.base_path, sets);
  if (!loaded.ok()) {
    rec.status = RunStatus::kBadInput;
    rec.message = loaded.errors[0].ToString();
    return rec;
  }
  const Scenario& s = loaded.scenario;
  const FilterParams* fp = nullptr;
  for (const FilterParams& f : s.filters) {
    if (f.name == filters[rec.filter]) fp = &f;
  }
  if (fp == nullptr) {
    rec.status = RunStatus::kBadInput;
    rec.message = "no filter '" + filters[rec.filter] + "' in the scenario";
    return rec;
  }
  std::unique_ptr<SafetyFilter> filter = SafetyFilter::Create(*fp, s.dimension);
  const SimWorld world = s.BuildWorld();
  SimulationConfig cfg = s.simulation;
  ExecutionOptions exec;
  exec.threads = opt.threads;
  RunSummary sum;
  if (opt.traces.empty()) {
    sum = Simulate(world, *filter, cfg, nullptr, &g_stop, exec);
  } else {
    // Keep the trace in memory, then write it under the HDF5 lock.
    cfg.record_every = std::max(1, opt.decimate);
    MemorySink mem;
    sum = Simulate(world, *filter, cfg, &mem, &g_stop, exec);
    static std::mutex h5_mutex;
    std::lock_guard<std::mutex> lock(h5_mutex);
    H5Writer out(opt.traces + "/run_" + std::to_string(run) + ".h5");
    WriteTraceHeader(&out, s.name, s.text, s.source_path, {fp->name}, world);
    TraceWriterOptions trace;  // The decimation is --decimate's.
    trace.output = s.output;
    H5TraceSink sink(&out, *fp, trace);
    sink.Begin(mem.info);
    const int na = mem.info.num_agents, n = mem.info.dim;
    for (std::size_t k = 0; k < mem.t.size(); ++k) {
      TraceFrame f;
      f.t = mem.t[k];
      f.p = &mem.p[k * na * n];
      f.v = &mem.v[k * na * n];
      f.v_star = &mem.v_star[k * na * n];
      f.v_c = &mem.v_c[k * na * n];
      f.d = &mem.d[k * na];
      f.status = &mem.status[k * na];
      f.active = &mem.active[k * na * kMaxQpVars];
      f.z = mem.z.data() + k * mem.info.total_state;
      f.min_distance = mem.min_distance[k];
      sink.Record(f);
    }
    sink.End(sum);
    if (!out.Commit() && !g_trace_failed.exchange(true)) {
      std::cerr << "--traces: " << out.error() << "\n";
    }
  }
  FillMetrics(sum, &rec);
  return rec;
}

void PrintSummary(const SweepHeader& h, const std::vector<RunRecord>& records) {
  std::cout
      << "per filter: runs, completed, collision rate, min_distance [min q05 median q95 max], "
         "max_vstar_rate [median q95 max], goals reached (of agents with goals), deadlocked "
         "agents, mean deadlock time per run (s)\n";
  for (std::size_t f = 0; f < h.filters.size(); ++f) {
    std::vector<double> md, rate;
    long runs = 0, done = 0, coll = 0;
    double goals = 0, goal_agents = 0, deadlocked = 0, deadlock_time = 0;
    for (const RunRecord& r : records) {
      if (r.filter != static_cast<int>(f)) continue;
      ++runs;
      if (r.status != RunStatus::kCompleted) continue;
      ++done;
      for (const auto& x : r.numbers) {
        if (x.first == "min_distance") md.push_back(x.second);
        if (x.first == "max_vstar_rate") rate.push_back(x.second);
        if (x.first == "collision" && x.second > 0.5) ++coll;
        if (x.first == "reached_goal") goals += x.second;
        if (x.first == "goal_agents") goal_agents += x.second;
        if (x.first == "deadlocked_agents") deadlocked += x.second;
      }
      for (const auto& a : r.arrays) {
        if (a.first != "deadlock_time") continue;
        for (double t : a.second) deadlock_time += t;
      }
    }
    std::printf("  %-12s %6ld %6ld  %5.1f %%  [%.4g %.4g %.4g %.4g %.4g]  [%.4g %.4g %.4g]\n",
                h.filters[f].c_str(), runs, done, done ? 100.0 * coll / done : 0.0, Quantile(md, 0),
                Quantile(md, 0.05), Quantile(md, 0.5), Quantile(md, 0.95), Quantile(md, 1),
                Quantile(rate, 0.5), Quantile(rate, 0.95), Quantile(rate, 1));
    if (goal_agents > 0) {
      std::printf("  %-12s goals %.0f / %.0f (%.1f %%)", "", goals, goal_agents,
                  100.0 * goals / goal_agents);
    } else {
      std::printf("  %-12s goals -", "");
    }
    std::printf(", deadlocked %.0f, deadlock time %.3g s\n", deadlocked,
                done ? deadlock_time / done : 0.0);
  }
}

/// Writes the table (and CSV); *written false when a file could not be
/// written (the previous file stays; the caller keeps the journal).
int Finish(const SweepHeader& h, std::vector<RunRecord>* records, const std::string& output,
           const std::string& csv, bool complete, bool quiet, bool* written = nullptr) {
  std::sort(records->begin(), records->end(),
            [](const RunRecord& a, const RunRecord& b) { return a.run < b.run; });
  std::string error;
  if (written != nullptr) *written = false;
  if (!WriteResults(output, h, *records, complete, &error)) {
    std::cerr << error << "\n";
    return kExitRunFailed;
  }
  if (!csv.empty() && !WriteCsv(csv, h, *records, &error)) {
    std::cerr << error << "\n";
    return kExitRunFailed;
  }
  if (written != nullptr) *written = true;
  if (!quiet) PrintSummary(h, *records);
  long failed = 0;
  for (const RunRecord& r : *records) failed += r.status != RunStatus::kCompleted ? 1 : 0;
  if (failed > 0)
    std::cerr << failed << " run(s) did not complete; see status and message in " << output << "\n";
  return failed > 0 || !complete ? kExitRunFailed : kExitOk;
}

}  // namespace

int RunSweep(const SweepOptions& opt) {
  SweepLoadResult loaded = LoadSweepFile(opt.sweep, opt.sets);
  for (const LoadMessage& e : loaded.errors) std::cerr << e.ToString() << "\n";
  if (!loaded.ok()) return kExitBadInput;
  const SweepSpec& spec = loaded.spec;
  Shard shard;
  std::string error;
  if (!ParseShard(opt.shard, &shard, &error)) {
    std::cerr << error << "\n";
    return kExitBadInput;
  }
  if (opt.jobs < 0 || opt.decimate < 1) {
    std::cerr << (opt.jobs < 0 ? "-j: must be >= 1" : "--decimate: must be >= 1") << "\n";
    return kExitBadInput;
  }
  if (opt.threads < 1 || opt.threads > kMaxThreads) {
    std::cerr << "--threads: must be an integer in [1, " << kMaxThreads << "] (got " << opt.threads
              << ")\n";
    return kExitBadInput;
  }
  // Filters: those named by the sweep, else every filter of the base scenario.
  std::vector<std::string> filters = spec.filters;
  if (filters.empty()) {
    const LoadResult base = LoadScenarioFile(spec.base_path, spec.ScenarioOverrides(0));
    for (const FilterParams& f : base.scenario.filters) filters.push_back(f.name);
  }
  SweepHeader h;
  h.fingerprint = Hex(SweepIdentity(spec));
  h.shard_k = shard.k;
  h.shard_n = shard.n;
  h.runs_total = spec.NumPoints() * static_cast<long>(filters.size());
  h.filters = filters;
  h.parameters = spec.ParameterPaths();
  h.sweep_text = spec.text;
  h.base_text = spec.base_text;
  h.base_sets = spec.base_sets;
  const std::string journal_path = opt.output + ".journal";
  // The output is no input, its directory is writable, and no other sweep writes it.
  for (const auto& [option, path] :
       {std::pair<std::string, std::string>{"-o", opt.output}, {"--csv", opt.csv}}) {
    if (path.empty()) continue;
    const std::string problem =
        OutputPathProblem(path, {opt.sweep, spec.base_path, journal_path}, option);
    if (!problem.empty()) {
      std::cerr << problem << "\n";
      return kExitBadInput;
    }
  }
  const OutputLock lock(opt.output);
  if (!lock.ok()) {
    std::cerr << lock.error() << "\n";
    return kExitBadInput;
  }

  // A finished sweep is never recomputed.
  std::vector<RunRecord> records;
  if (FileExists(opt.output)) {
    std::string journal;
    bool complete = false;
    SweepHeader old;
    std::size_t good = 0;
    if (!ReadResultsJournal(opt.output, &journal, &complete, &error) ||
        !ParseJournal(journal, &old, &records, &good, &error)) {
      std::cerr << opt.output << ": exists and is not a results file of safeqp sweep (" << error
                << "); remove it or choose another -o\n";
      return kExitBadInput;
    }
    if (old.fingerprint != h.fingerprint || old.shard_k != h.shard_k || old.shard_n != h.shard_n) {
      std::cerr
          << opt.output
          << ": holds results of a different sweep or shard; remove it or choose another -o\n";
      return kExitBadInput;
    }
    if (complete) {
      if (!opt.quiet) std::cout << opt.output << ": finished sweep, nothing to compute\n";
      bool written = false;
      const int code = Finish(h, &records, opt.output, opt.csv, true, opt.quiet, &written);
      if (written) std::remove(journal_path.c_str());
      return code;
    }
  }
  // Resume from the journal (its well-formed prefix). A journal without one
  // complete line was killed while writing its header: it holds no run.
  const bool resume =
      FileExists(journal_path) && ReadAll(journal_path).find('\n') != std::string::npos;
  if (resume) {
    const std::string text = ReadAll(journal_path);
    SweepHeader old;
    std::vector<RunRecord> done;
    std::size_t good = 0;
    if (!ParseJournal(text, &old, &done, &good, &error)) {
      std::cerr << journal_path << ": " << error << "; remove it to start over\n";
      return kExitBadInput;
    }
    if (old.fingerprint != h.fingerprint || old.shard_k != h.shard_k || old.shard_n != h.shard_n) {
      std::cerr << journal_path
                << ": belongs to a different sweep or shard; remove it or choose another -o\n";
      return kExitBadInput;
    }
    for (RunRecord& r : done) records.push_back(std::move(r));
    if (good < text.size()) {
      // Drop a torn last line before appending (the journal itself stays on failure).
      const std::string tmp = journal_path + ".tmp";
      std::ofstream f(tmp, std::ios::binary);
      f.write(text.data(), static_cast<std::streamsize>(good));
      f.close();
      if (!f || std::rename(tmp.c_str(), journal_path.c_str()) != 0) {
        std::cerr << journal_path << ": cannot drop its torn last line (" << std::strerror(errno)
                  << "); the journal is kept as it was\n";
        std::remove(tmp.c_str());
        return kExitRunFailed;
      }
    }
  } else {
    std::ofstream f(journal_path, std::ios::binary);
    f << HeaderLine(h) << "\n";
    f.close();
    if (!f) {
      std::cerr << journal_path << ": cannot write the journal (" << std::strerror(errno) << ")\n";
      std::remove(journal_path.c_str());  // Holds no run yet.
      return kExitRunFailed;
    }
  }
  std::set<long> finished;
  for (const RunRecord& r : records) finished.insert(r.run);
  std::vector<long> todo;
  for (long r = 0; r < h.runs_total; ++r) {
    if (shard.Contains(r) && !finished.count(r)) todo.push_back(r);
  }
  long shard_total = 0;
  for (long r = 0; r < h.runs_total; ++r) shard_total += shard.Contains(r) ? 1 : 0;
  if (!opt.traces.empty() && ::access(opt.traces.c_str(), W_OK) != 0) {
    std::cerr << "--traces " << opt.traces << ": not a writable directory\n";
    return kExitBadInput;
  }

  std::FILE* journal = std::fopen(journal_path.c_str(), "ab");
  if (journal == nullptr) {
    std::cerr << journal_path << ": cannot append to the journal\n";
    return kExitRunFailed;
  }
  // Runs in parallel x threads per run never exceed the cores.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int fit = std::max(1, cores / opt.threads);
  int jobs = opt.jobs > 0 ? opt.jobs : fit;
  if (jobs > fit) {
    std::cerr << "note: -j " << jobs << " x --threads " << opt.threads << " exceeds the " << cores
              << " cores; running " << fit << " runs at a time\n";
    jobs = fit;
  }
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::condition_variable cv;
  long completed_now = 0;
  std::string journal_error;  // The first failed journal write; stops the sweep.
  g_stop.store(false);
  g_trace_failed.store(false);
  const auto previous_int = std::signal(SIGINT, OnSweepSignal);
  const auto previous_term = std::signal(SIGTERM, OnSweepSignal);
  auto worker = [&]() {
    for (;;) {
      if (g_stop.load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= todo.size()) return;
      RunRecord rec = ExecuteRun(spec, filters, todo[i], opt);
      if (rec.status == RunStatus::kInterrupted) return;  // Not finished: rerun on resume.
      const std::string line = RecordLine(rec) + "\n";
      std::lock_guard<std::mutex> lock(mu);
      if (!journal_error.empty()) return;
      errno = 0;
      if (std::fwrite(line.data(), 1, line.size(), journal) != line.size() ||
          std::fflush(journal) != 0) {
        // A run not in the journal is not finished: resume recomputes it (a torn line is dropped).
        journal_error = journal_path + ": cannot append to the journal (" +
                        std::strerror(errno != 0 ? errno : EIO) + ")";
        g_stop.store(true);
        cv.notify_all();
        return;
      }
      records.push_back(std::move(rec));
      ++completed_now;
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < jobs; ++k) pool.emplace_back(worker);
  const bool tty = !opt.quiet && ::isatty(STDERR_FILENO);
  const auto start = std::chrono::steady_clock::now();
  {
    std::unique_lock<std::mutex> lock(mu);
    while (completed_now < static_cast<long>(todo.size()) && !g_stop.load()) {
      cv.wait_for(lock, std::chrono::milliseconds(200));
      if (!tty) continue;
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = el > 0 ? completed_now / el : 0.0;
      const long done = static_cast<long>(records.size());
      const double eta = rate > 0 ? (todo.size() - completed_now) / rate : 0.0;
      const int width = 30;
      const int fill = shard_total ? static_cast<int>(width * done / shard_total) : width;
      std::fprintf(stderr, "\r[%s%s] %ld/%ld runs, %.1f runs/s, ETA %.0f s ",
                   std::string(fill, '#').c_str(), std::string(width - fill, ' ').c_str(), done,
                   shard_total, rate, eta);
    }
  }
  for (std::thread& t : pool) t.join();
  if (std::fclose(journal) != 0 && journal_error.empty()) {
    journal_error = journal_path + ": cannot write the journal (" + std::strerror(errno) + ")";
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  if (tty) std::fprintf(stderr, "\n");
  if (!journal_error.empty()) {
    std::cerr << journal_error << "; " << records.size() << " of " << shard_total
              << " runs are safe in it; free space and rerun the same command to resume\n";
    return kExitRunFailed;
  }
  const bool complete = static_cast<long>(records.size()) == shard_total;
  if (!complete) {
    std::cerr << "interrupted: " << records.size() << " of " << shard_total << " runs are in "
              << journal_path << "; rerun the same command to resume\n";
    return kExitRunFailed;
  }
  bool written = false;
  const int code = Finish(h, &records, opt.output, opt.csv, true, opt.quiet, &written);
  if (!written) {
    // Every computed run is still in the journal: the same command writes the table again.
    std::cerr << "the journal " << journal_path << " keeps all " << records.size()
              << " runs; free space and rerun the same command to write the table\n";
    return kExitRunFailed;
  }
  std::remove(journal_path.c_str());
  return g_trace_failed.load() ? kExitRunFailed : code;
}

namespace {

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string output;
  std::string csv;
};

int RunMerge(const MergeOptions& opt) {
  for (const auto& [option, path] :
       {std::pair<std::string, std::string>{"-o", opt.output}, {"--csv", opt.csv}}) {
    if (path.empty()) continue;
    const std::string problem = OutputPathProblem(path, opt.inputs, option);
    if (!problem.empty()) {
      std::cerr << problem << "\n";
      return kExitBadInput;
    }
  }
  const OutputLock lock(opt.output);
  if (!lock.ok()) {
    std::cerr << lock.error() << "\n";
    return kExitBadInput;
  }
  SweepHeader h;
  std::vector<RunRecord> all;
  std::set<int> shards;
  for (std::size_t i = 0; i < opt.inputs.size(); ++i) {
    std::string journal, error;
    bool complete = false;
    SweepHeader sh;
    std::vector<RunRecord> recs;
    std::size_t good = 0;
    if (!ReadResultsJournal(opt.inputs[i], &journal, &complete, &error) ||
        !ParseJournal(journal, &sh, &recs, &good, &error)) {
      std::cerr << opt.inputs[i] << ": " << error << "\n";
      return kExitBadInput;
    }
    if (!complete) {
      std::cerr << opt.inputs[i] << ": the shard is not finished; rerun its sweep command first\n";
      return kExitBadInput;
    }
    if (i == 0) {
      h = sh;
    } else if (sh.fingerprint != h.fingerprint) {
      std::cerr << opt.inputs[i] << ": belongs to a different sweep than " << opt.inputs[0]
                << " (fingerprint " << sh.fingerprint << " vs " << h.fingerprint << ")\n";
      return kExitBadInput;
    } else if (sh.shard_n != h.shard_n) {
      std::cerr << opt.inputs[i] << ": is shard " << sh.shard_k << "/" << sh.shard_n << " but "
                << opt.inputs[0] << " is shard " << h.shard_k << "/" << h.shard_n
                << " (shards of one split have the same N)\n";
      return kExitBadInput;
    }
    if (!shards.insert(sh.shard_k).second) {
      std::cerr << opt.inputs[i] << ": shard " << sh.shard_k << "/" << sh.shard_n
                << " given twice\n";
      return kExitBadInput;
    }
    for (RunRecord& r : recs) all.push_back(std::move(r));
  }
  const bool complete = static_cast<int>(shards.size()) == h.shard_n;
  if (!complete) {
    std::cerr << "merge: " << shards.size() << " of " << h.shard_n
              << " shards given; the table is written but marked incomplete\n";
  }
  h.shard_k = h.shard_n = 1;
  return Finish(h, &all, opt.output, opt.csv, complete, false);
}

}  // namespace

void AddSweepCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run a parameter sweep in parallel into an HDF5 results table (resumable)");
  cmd->add_option("sweep", opt->sweep, "Sweep YAML file (schema: scenarios/README.md)")->required();
  cmd->add_option("-o,--output", opt->output, "Output HDF5 results table")->required();
  cmd->add_option("--set", opt->sets,
                  "Override a field of the base scenario for every point, PATH=VALUE with VALUE "
                  "in YAML syntax, e.g. --set simulation.duration=5 (repeatable; not on a path "
                  "an axis sets; part of the sweep's identity)")
      ->allow_extra_args(false);
  cmd->add_option("-j,--jobs", opt->jobs, "Parallel runs (default: cores / --threads; never more)");
  cmd->add_option("--threads", opt->threads,
                  "Threads within each run, for sweeps of many-agent scenes (default 1); results "
                  "do not depend on it");
  cmd->add_option("--shard", opt->shard,
                  "Run only part K of N (K/N, 1 <= K <= N); combine with merge");
  cmd->add_option("--csv", opt->csv, "Also write the table as CSV");
  cmd->add_option("--traces", opt->traces,
                  "Write a trace per run into this directory (off by default)");
  cmd->add_option("--decimate", opt->decimate, "Record every K-th step in --traces files");
  cmd->add_flag("-q,--quiet", opt->quiet, "No progress bar and no summary");
  cmd->callback([opt, exit_code]() { *exit_code = RunSweep(*opt); });

  auto mopt = std::make_shared<MergeOptions>();
  CLI::App* merge = app.add_subcommand(
      "merge", "Combine the shard files of one sweep into the table a single run produces");
  merge->add_option("shards", mopt->inputs, "Shard result files (from sweep --shard K/N)")
      ->required();
  merge->add_option("-o,--output", mopt->output, "Output HDF5 results table")->required();
  merge->add_option("--csv", mopt->csv, "Also write the table as CSV");
  merge->callback([mopt, exit_code]() { *exit_code = RunMerge(*mopt); });
}

}  // namespace safeqp::app
