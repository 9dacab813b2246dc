// What a `safeqp run` needs, estimated before it starts, so that a request
// that cannot fit is refused with the estimate (bad input, exit 2) instead of
// filling the disk hours later or being killed by the kernel.
//
// Two checks, both cheap (no model is built; two system calls):
//   disk    the trace's upper bound (EstimateTraceBytes, uncompressed: the
//           compression only shrinks it, plus a chunk per dataset for the
//           partly filled last ones) against the space available to
//           the user on the output's file system (statvfs f_bavail x f_frsize
//           of the output's directory, where the temporary file is written);
//   memory  EstimateRunMemory against physical memory
//           (sysconf _SC_PHYS_PAGES x _SC_PAGE_SIZE).
// A figure that cannot be determined (0) is not checked.
#ifndef SAFEQP_IO_RUN_PLAN_H_
#define SAFEQP_IO_RUN_PLAN_H_

#include <cstdint>
#include <string>

#include "safeqp/core/scenario.h"

namespace safeqp {

/// The estimates behind a run's checks. Plain value type.
struct RunPlan {
  int runs = 1;                   ///< Filters simulated into the file.
  int threads = 1;                ///< Threads per run.
  std::uint64_t agents = 0;       ///< Agents simulated.
  int record_every = 1;           ///< Decimation of every run (ResolveRecordEvery).
  std::uint64_t frames = 0;       ///< Frames per complete run (TraceFrames).
  std::uint64_t frame_bytes = 0;  ///< Uncompressed bytes per frame (TraceFrameBytes).
  /// Upper bound of the trace file but for a few kB of metadata per run:
  /// the uncompressed data of every run (EstimateTraceBytes) plus one whole
  /// chunk per dataset of every run (the last chunk may be partly filled).
  std::uint64_t trace_bytes = 0;
  std::string directory;             ///< Where the trace is written.
  std::uint64_t free_bytes = 0;      ///< Available there; 0 when unknown.
  std::uint64_t memory_bytes = 0;    ///< EstimateRunMemory.
  std::uint64_t physical_bytes = 0;  ///< Physical memory; 0 when unknown.
};

/// Rough memory a run of `s` allocates once the scenario is loaded, bytes:
/// per agent 4 KiB + 32 (n_z + n)^2 (state, buffers, metrics, the actuation
/// model and its discretisation; n_z actuation states, n the dimension), per
/// thread 40 (agents + obstacles) (a filter evaluation's workspace), and the
/// trace writer's buffers and HDF5 chunk cache (2 kTraceChunkBytes per
/// dataset, plus one frame). Builds no model.
std::uint64_t EstimateRunMemory(const Scenario& s, int threads);

/// The plan of `runs` runs of the valid scenario `s` into `path` with
/// `threads` threads (>= 1): the decimation, the estimates, and the free
/// space and physical memory of this machine.
RunPlan PlanRun(const Scenario& s, int runs, const std::string& path, int threads);

/// "" when `plan` fits; else why not, with the estimate, what is available
/// and what would make it fit.
std::string RunPlanProblem(const RunPlan& plan);

/// "1.5 GiB", "730 MiB", "12 KiB", "100 B".
std::string FormatBytes(std::uint64_t bytes);

}  // namespace safeqp

#endif  // SAFEQP_IO_RUN_PLAN_H_
