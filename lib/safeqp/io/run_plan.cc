#include "safeqp/io/run_plan.h"

#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "safeqp/io/trace_writer.h"

namespace safeqp {

namespace {

/// Directory holding `path` (its temporary file is written there too).
std::string DirectoryOf(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

}  // namespace

std::string FormatBytes(std::uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double x = static_cast<double>(bytes);
  int u = 0;
  while (x >= 1024 && u < 6) x /= 1024, ++u;
  char buf[32];
  std::snprintf(buf, sizeof buf, x < 10 && u > 0 ? "%.1f %s" : "%.0f %s", x, units[u]);
  return buf;
}

std::uint64_t EstimateRunMemory(const Scenario& s, int threads) {
  const std::uint64_t n = static_cast<std::uint64_t>(s.dimension);
  std::uint64_t agents = 0;
  for (const AgentSpec& a : s.agents) {
    const std::uint64_t m = static_cast<std::uint64_t>(a.actuation.StateDim()) + n;
    agents += 4096 + 32 * m * m;
  }
  const std::uint64_t per_thread = 40 * (s.agents.size() + s.obstacles.size());
  const std::uint64_t writer =
      2 * kTraceChunkBytes * (kNumTraceFields + 1) + TraceFrameBytes(RecordedShape(s));
  return agents + static_cast<std::uint64_t>(std::max(threads, 1)) * per_thread + writer;
}

RunPlan PlanRun(const Scenario& s, int runs, const std::string& path, int threads) {
  RunPlan plan;
  plan.runs = runs;
  plan.threads = threads;
  plan.agents = s.agents.size();
  plan.record_every = ResolveRecordEvery(s, runs);
  const TraceShape shape = RecordedShape(s);
  const long steps = s.simulation.Steps();
  plan.frames = TraceFrames(steps, plan.record_every);
  plan.frame_bytes = TraceFrameBytes(shape);
  plan.trace_bytes = EstimateTraceBytes(shape, steps, plan.record_every, runs) +
                     static_cast<std::uint64_t>(runs) * (kNumTraceFields + 1) * kTraceChunkBytes;
  plan.directory = DirectoryOf(path);
  struct statvfs fs;
  if (::statvfs(plan.directory.c_str(), &fs) == 0) {
    plan.free_bytes = static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize;
  }
  plan.memory_bytes = EstimateRunMemory(s, threads);
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) {
    plan.physical_bytes = static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page);
  }
  return plan;
}

std::string RunPlanProblem(const RunPlan& p) {
  if (p.free_bytes > 0 && p.trace_bytes > p.free_bytes) {
    return "the trace needs up to " + FormatBytes(p.trace_bytes) + " (" + std::to_string(p.runs) +
           " run(s) x " + std::to_string(p.frames) + " frames x " + FormatBytes(p.frame_bytes) +
           " per frame before compression, plus partly filled chunks) but " + p.directory +
           " has " + FormatBytes(p.free_bytes) +
           " free; record fewer frames (simulation.record_every or --record-every; now " +
           std::to_string(p.record_every) +
           "), fewer fields (output.fields) or fewer agents (output.agents)";
  }
  if (p.physical_bytes > 0 && p.memory_bytes > p.physical_bytes) {
    return "the simulation needs about " + FormatBytes(p.memory_bytes) + " of memory (" +
           std::to_string(p.agents) + " agents, " + std::to_string(p.threads) +
           " thread(s)) but this machine has " + FormatBytes(p.physical_bytes) +
           "; simulate fewer agents or use fewer threads";
  }
  return "";
}

}  // namespace safeqp
