#include "safeqp/io/sweep_engine.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "safeqp/core/safety_filter.h"
#include "safeqp/core/simulator.h"
#include "safeqp/core/thread_pool.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/output_guard.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/trace_writer.h"

namespace safeqp {

namespace {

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

/// What point `point` of `spec` loads: the base text with its overrides.
LoadResult LoadPoint(const SweepSpec& spec, const std::vector<std::string>& sets) {
  return LoadScenarioText(spec.base_text, spec.base_path, sets);
}

/// True for the YAML text of a number or a boolean: a value that never names
/// a file.
bool IsNumberOrBool(const std::string& v) {
  for (const char* b : {"true", "True", "TRUE", "false", "False", "FALSE"}) {
    if (v == b) return true;
  }
  if (v.empty() || v.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;
  char* end = nullptr;
  std::strtod(v.c_str(), &end);
  return end == v.c_str() + v.size();
}

void Report(const SweepRunOptions& opt, const std::string& line) {
  if (opt.report) opt.report(line);
}

/// Sorts the records and writes the table (and CSV); false with the reason
/// reported when a file could not be written (the previous file stays).
bool WriteTables(const SweepHeader& h, std::vector<RunRecord>* records, const std::string& output,
                 const std::string& csv, bool complete,
                 const std::function<void(const std::string&)>& report) {
  std::sort(records->begin(), records->end(),
            [](const RunRecord& a, const RunRecord& b) { return a.run < b.run; });
  std::string error;
  if (!WriteResults(output, h, *records, complete, &error) ||
      (!csv.empty() && !WriteCsv(csv, h, *records, &error))) {
    if (report) report(error);
    return false;
  }
  return true;
}

long FailedRuns(const std::vector<RunRecord>& records) {
  long failed = 0;
  for (const RunRecord& r : records) failed += r.status != RunStatus::kCompleted ? 1 : 0;
  return failed;
}

}  // namespace

std::uint64_t SweepIdentity(const SweepSpec& spec) {
  // Mixed radix over the axes (last fastest), then the random axis: the
  // stride of axis a is the product of the sizes after it.
  const std::size_t axes = spec.axes.size();
  std::vector<long> stride(axes, 1);
  long after = spec.random_count > 0 ? spec.random_count : 1;
  for (std::size_t a = axes; a-- > 0;) {
    stride[a] = after;
    after *= static_cast<long>(spec.axes[a].size());
  }
  // The axes that may name a file: those with a value that is not a number
  // or a boolean (random parameters are numbers).
  std::vector<std::size_t> naming;
  for (std::size_t a = 0; a < axes; ++a) {
    bool numeric = true;
    for (const std::vector<std::string>& values : spec.axes[a].values) {
      for (const std::string& v : values) numeric = numeric && IsNumberOrBool(v);
    }
    if (!numeric) naming.push_back(a);
  }
  std::set<std::string> files;
  if (spec.NumPoints() > 0) {
    // Every combination of the naming axes, the others at their first value.
    std::vector<long> index(naming.size(), 0);
    for (;;) {
      long point = 0;
      for (std::size_t k = 0; k < naming.size(); ++k) point += index[k] * stride[naming[k]];
      const LoadResult r = LoadPoint(spec, spec.ScenarioOverrides(point));
      for (const AgentSpec& a : r.scenario.agents) {
        if (!a.actuation.model_file.empty()) files.insert(a.actuation.model_file);
      }
      std::size_t k = naming.size();
      while (k > 0 && ++index[k - 1] == static_cast<long>(spec.axes[naming[k - 1]].size())) {
        index[--k] = 0;
      }
      if (k == 0) break;
    }
  }
  std::uint64_t h = spec.Fingerprint();
  // Contents only (the tree may move); unreadable: empty, its runs fail.
  for (const std::string& f : files) h = Fnv1a(ReadAll(f), h);
  return h;
}

std::vector<std::string> SweepFilters(const SweepSpec& spec) {
  std::vector<std::string> filters = spec.filters;
  if (filters.empty()) {
    const LoadResult base = LoadPoint(spec, spec.ScenarioOverrides(0));
    for (const FilterParams& f : base.scenario.filters) filters.push_back(f.name);
  }
  return filters;
}

SweepHeader MakeSweepHeader(const SweepSpec& spec, const std::vector<std::string>& filters,
                            const Shard& shard) {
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
  return h;
}

RunRecord ExecuteRun(const SweepSpec& spec, const std::vector<std::string>& filters, long run,
                     int threads, const RunTraceOptions& trace, const std::atomic<bool>* cancel,
                     std::string* trace_error) {
  RunRecord rec;
  rec.run = run;
  rec.point = run / static_cast<long>(filters.size());
  rec.filter = static_cast<int>(run % static_cast<long>(filters.size()));
  rec.seed = PointSeed(spec.seed, rec.point);
  std::vector<std::string> sets = spec.Overrides(rec.point);
  for (const std::string& s : sets) rec.params.push_back(s.substr(s.find('=') + 1));
  sets.insert(sets.begin(), spec.base_sets.begin(), spec.base_sets.end());
  sets.push_back("simulation.seed=" + std::to_string(rec.seed));
  const LoadResult loaded = LoadPoint(spec, sets);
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
  exec.threads = threads;
  RunSummary sum;
  if (trace.directory.empty()) {
    sum = Simulate(world, *filter, cfg, nullptr, cancel, exec);
  } else {
    // Keep the trace in memory, then write it under the HDF5 lock.
    cfg.record_every = std::max(1, trace.decimate);
    MemorySink mem;
    sum = Simulate(world, *filter, cfg, &mem, cancel, exec);
    static std::mutex h5_mutex;
    std::lock_guard<std::mutex> lock(h5_mutex);
    H5Writer out(trace.directory + "/run_" + std::to_string(run) + ".h5");
    WriteTraceHeader(&out, s.name, s.text, s.source_path, {fp->name}, world);
    TraceWriterOptions options;  // The decimation is trace.decimate's.
    options.output = s.output;
    WriteMemoryTrace(&out, *fp, options, mem, sum);
    if (!out.Commit() && trace_error != nullptr) *trace_error = out.error();
  }
  FillMetrics(sum, &rec);
  return rec;
}

SweepResult ExecuteSweep(const SweepSpec& spec, const SweepRunOptions& opt) {
  SweepResult result;
  auto refuse = [&](const std::string& why) {
    Report(opt, why);
    result.outcome = SweepOutcome::kBadInput;
    return result;
  };
  auto write_failed = [&](const std::string& why) {
    Report(opt, why);
    result.outcome = SweepOutcome::kWriteFailed;
    return result;
  };
  if (opt.jobs < 0 || opt.trace.decimate < 1) {
    return refuse(opt.jobs < 0 ? "-j: must be >= 1" : "--decimate: must be >= 1");
  }
  if (opt.threads < 1 || opt.threads > kMaxThreads) {
    return refuse("--threads: must be an integer in [1, " + std::to_string(kMaxThreads) +
                  "] (got " + std::to_string(opt.threads) + ")");
  }
  if (opt.shard.n < 1 || opt.shard.k < 1 || opt.shard.k > opt.shard.n) {
    return refuse("--shard " + std::to_string(opt.shard.k) + "/" + std::to_string(opt.shard.n) +
                  ": expected K/N with 1 <= K <= N");
  }
  const Shard shard = opt.shard;
  const std::vector<std::string> filters = SweepFilters(spec);
  SweepHeader& h = result.header;
  h = MakeSweepHeader(spec, filters, shard);
  const std::string journal_path = opt.output + ".journal";
  // The output is no input, its directory is writable, and no other sweep writes it.
  for (const auto& [option, path] :
       {std::pair<std::string, std::string>{"-o", opt.output}, {"--csv", opt.csv}}) {
    if (path.empty()) continue;
    const std::string problem =
        OutputPathProblem(path, {spec.source_path, spec.base_path, journal_path}, option);
    if (!problem.empty()) return refuse(problem);
  }
  const OutputLock lock(opt.output);
  if (!lock.ok()) return refuse(lock.error());

  // A finished sweep is never recomputed.
  std::vector<RunRecord>& records = result.records;
  std::string error;
  if (FileExists(opt.output)) {
    std::string journal;
    bool complete = false;
    SweepHeader old;
    std::size_t good = 0;
    if (!ReadResultsJournal(opt.output, &journal, &complete, &error) ||
        !ParseJournal(journal, &old, &records, &good, &error)) {
      return refuse(opt.output + ": exists and is not a results file of safeqp sweep (" + error +
                    "); remove it or choose another -o");
    }
    if (old.fingerprint != h.fingerprint || old.shard_k != h.shard_k || old.shard_n != h.shard_n) {
      return refuse(
          opt.output +
          ": holds results of a different sweep or shard; remove it or choose another -o");
    }
    if (complete) {
      result.already_finished = true;
      if (!WriteTables(h, &records, opt.output, opt.csv, true, opt.report)) {
        result.outcome = SweepOutcome::kWriteFailed;
        return result;
      }
      std::remove(journal_path.c_str());
      result.failed_runs = FailedRuns(records);
      result.outcome = result.failed_runs > 0 ? SweepOutcome::kRunsFailed : SweepOutcome::kComplete;
      return result;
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
      return refuse(journal_path + ": " + error + "; remove it to start over");
    }
    if (old.fingerprint != h.fingerprint || old.shard_k != h.shard_k || old.shard_n != h.shard_n) {
      return refuse(journal_path +
                    ": belongs to a different sweep or shard; remove it or choose another -o");
    }
    for (RunRecord& r : done) records.push_back(std::move(r));
    if (good < text.size()) {
      // Drop a torn last line before appending (the journal itself stays on failure).
      const std::string tmp = journal_path + ".tmp";
      std::ofstream f(tmp, std::ios::binary);
      f.write(text.data(), static_cast<std::streamsize>(good));
      f.close();
      if (!f || std::rename(tmp.c_str(), journal_path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        std::remove(tmp.c_str());
        return write_failed(journal_path + ": cannot drop its torn last line (" + why +
                            "); the journal is kept as it was");
      }
    }
  } else {
    std::ofstream f(journal_path, std::ios::binary);
    f << HeaderLine(h) << "\n";
    f.close();
    if (!f) {
      const std::string why = std::strerror(errno);
      std::remove(journal_path.c_str());  // Holds no run yet.
      return write_failed(journal_path + ": cannot write the journal (" + why + ")");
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
  if (!opt.trace.directory.empty() && ::access(opt.trace.directory.c_str(), W_OK) != 0) {
    return refuse("--traces " + opt.trace.directory + ": not a writable directory");
  }

  std::FILE* journal = std::fopen(journal_path.c_str(), "ab");
  if (journal == nullptr) return write_failed(journal_path + ": cannot append to the journal");
  // Runs in parallel x threads per run never exceed the cores.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int fit = std::max(1, cores / opt.threads);
  int jobs = opt.jobs > 0 ? opt.jobs : fit;
  if (jobs > fit) {
    Report(opt, "note: -j " + std::to_string(jobs) + " x --threads " + std::to_string(opt.threads) +
                    " exceeds the " + std::to_string(cores) + " cores; running " +
                    std::to_string(fit) + " runs at a time");
    jobs = fit;
  }
  std::atomic<bool> own_stop{false};
  std::atomic<bool>* stop = opt.stop != nullptr ? opt.stop : &own_stop;
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::condition_variable cv;
  long completed_now = 0;
  std::string journal_error;  // The first failed journal write; stops the sweep.
  std::string trace_error;    // The first failed trace file; reported once.
  auto worker = [&]() {
    for (;;) {
      if (stop->load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= todo.size()) return;
      std::string trace_why;
      RunRecord rec = ExecuteRun(spec, filters, todo[i], opt.threads, opt.trace, stop, &trace_why);
      if (rec.status == RunStatus::kInterrupted) return;  // Not finished: rerun on resume.
      const std::string line = RecordLine(rec) + "\n";
      std::lock_guard<std::mutex> lock(mu);
      if (!trace_why.empty() && trace_error.empty()) {
        trace_error = trace_why;
        Report(opt, "--traces: " + trace_why);
      }
      if (!journal_error.empty()) return;
      errno = 0;
      if (std::fwrite(line.data(), 1, line.size(), journal) != line.size() ||
          std::fflush(journal) != 0) {
        // A run not in the journal is not finished: resume recomputes it (a torn line is dropped).
        journal_error = journal_path + ": cannot append to the journal (" +
                        std::strerror(errno != 0 ? errno : EIO) + ")";
        stop->store(true);
        cv.notify_all();
        return;
      }
      records.push_back(std::move(rec));
      ++completed_now;
      cv.notify_all();
    }
  };
  if (opt.running) opt.running(true);
  std::vector<std::thread> pool;
  for (int k = 0; k < jobs; ++k) pool.emplace_back(worker);
  const auto start = std::chrono::steady_clock::now();
  {
    std::unique_lock<std::mutex> lock(mu);
    while (completed_now < static_cast<long>(todo.size()) && !stop->load()) {
      cv.wait_for(lock, std::chrono::milliseconds(200));
      if (!opt.progress) continue;
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      opt.progress(static_cast<long>(records.size()), shard_total, completed_now, seconds);
    }
  }
  for (std::thread& t : pool) t.join();
  if (opt.running) opt.running(false);
  if (std::fclose(journal) != 0 && journal_error.empty()) {
    journal_error = journal_path + ": cannot write the journal (" + std::strerror(errno) + ")";
  }
  if (!journal_error.empty()) {
    return write_failed(journal_error + "; " + std::to_string(records.size()) + " of " +
                        std::to_string(shard_total) +
                        " runs are safe in it; free space and rerun the same command to resume");
  }
  if (static_cast<long>(records.size()) != shard_total) {
    Report(opt, "interrupted: " + std::to_string(records.size()) + " of " +
                    std::to_string(shard_total) + " runs are in " + journal_path +
                    "; rerun the same command to resume");
    result.outcome = SweepOutcome::kInterrupted;
    return result;
  }
  if (!WriteTables(h, &records, opt.output, opt.csv, true, opt.report)) {
    // Every computed run is still in the journal: the same command writes the table again.
    return write_failed("the journal " + journal_path + " keeps all " +
                        std::to_string(records.size()) +
                        " runs; free space and rerun the same command to write the table");
  }
  std::remove(journal_path.c_str());
  result.failed_runs = FailedRuns(records);
  result.outcome = result.failed_runs > 0 || !trace_error.empty() ? SweepOutcome::kRunsFailed
                                                                  : SweepOutcome::kComplete;
  return result;
}

SweepResult MergeSweepShards(const std::vector<std::string>& inputs, const std::string& output,
                             const std::string& csv,
                             const std::function<void(const std::string&)>& report) {
  SweepResult result;
  auto refuse = [&](const std::string& why) {
    if (report) report(why);
    result.outcome = SweepOutcome::kBadInput;
    return result;
  };
  for (const auto& [option, path] :
       {std::pair<std::string, std::string>{"-o", output}, {"--csv", csv}}) {
    if (path.empty()) continue;
    const std::string problem = OutputPathProblem(path, inputs, option);
    if (!problem.empty()) return refuse(problem);
  }
  const OutputLock lock(output);
  if (!lock.ok()) return refuse(lock.error());
  SweepHeader& h = result.header;
  std::vector<RunRecord>& all = result.records;
  std::set<int> shards;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    std::string journal, error;
    bool complete = false;
    SweepHeader sh;
    std::vector<RunRecord> recs;
    std::size_t good = 0;
    if (!ReadResultsJournal(inputs[i], &journal, &complete, &error) ||
        !ParseJournal(journal, &sh, &recs, &good, &error)) {
      return refuse(inputs[i] + ": " + error);
    }
    if (!complete) {
      return refuse(inputs[i] + ": the shard is not finished; rerun its sweep command first");
    }
    if (i == 0) {
      h = sh;
    } else if (sh.fingerprint != h.fingerprint) {
      return refuse(inputs[i] + ": belongs to a different sweep than " + inputs[0] +
                    " (fingerprint " + sh.fingerprint + " vs " + h.fingerprint + ")");
    } else if (sh.shard_n != h.shard_n) {
      return refuse(inputs[i] + ": is shard " + std::to_string(sh.shard_k) + "/" +
                    std::to_string(sh.shard_n) + " but " + inputs[0] + " is shard " +
                    std::to_string(h.shard_k) + "/" + std::to_string(h.shard_n) +
                    " (shards of one split have the same N)");
    }
    if (!shards.insert(sh.shard_k).second) {
      return refuse(inputs[i] + ": shard " + std::to_string(sh.shard_k) + "/" +
                    std::to_string(sh.shard_n) + " given twice");
    }
    for (RunRecord& r : recs) all.push_back(std::move(r));
  }
  const bool complete = static_cast<int>(shards.size()) == h.shard_n;
  if (!complete && report) {
    report("merge: " + std::to_string(shards.size()) + " of " + std::to_string(h.shard_n) +
           " shards given; the table is written but marked incomplete");
  }
  h.shard_k = h.shard_n = 1;
  if (!WriteTables(h, &all, output, csv, complete, report)) {
    result.outcome = SweepOutcome::kWriteFailed;
    return result;
  }
  result.failed_runs = FailedRuns(all);
  result.outcome =
      result.failed_runs > 0 || !complete ? SweepOutcome::kRunsFailed : SweepOutcome::kComplete;
  return result;
}

}  // namespace safeqp
