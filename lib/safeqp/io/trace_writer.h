// HDF5 trace of simulation runs (the layout `safeqp run` documents).
//
//   /                        attrs: safeqp_version, scenario_name, scenario (text), source,
//                            units ("SI: m, s, m/s"), runs (names of the run groups)
//   /obstacles               (obstacles, n) m; attr names
//   /<run>/t                 (T)           s; always recorded
//   /<run>/p, v, v_star, v_c (T, A, n)     float64, m, m/s
//   /<run>/d                 (T, A)        float64, relaxation parameter d_i
//   /<run>/status            (T, A)        int8 FilterStatus: 0 ok, 1 infeasible, 2 braking,
//                                          3 singular, 4 solver_failure
//   /<run>/active            (T, A, 4)     int32, active QP rows (-1 padded)
//   /<run>/z                 (T, Z)        float64, actuation states of the recorded agents,
//                                          concatenated (absent when they have none)
//   /<run>/min_distance      (T)           smallest pair distance at t over every agent and
//                                          obstacle (recorded or not), m
//   /<run> attrs             agent_names     the A recorded agents (axis 1 of the datasets)
//                            recorded_agents their indices among the scenario's agents (int64)
//                            num_agents      agents in the scenario
//                            recorded_fields names of the datasets present, "t" first
//                            state_offsets   A + 1 offsets of each recorded agent's states in z
//                            record_every    the decimation; record_every_auto 1 when `run`
//                                            chose it (AutoRecordEvery), else 0
//                            filter_type and parameters, and every metric of `run --json`
//                            (per-agent metrics over all num_agents agents, scenario order)
//
// Every dataset carries a `units` attribute (TraceFieldUnits); the scenario
// text is a variable-length UTF-8 string of any size (h5_writer.h).
//
// T frames: step 0, every record_every-th step, and the last step. A and the
// datasets present follow the scenario's `output:` (OutputConfig; default:
// every agent, every field); a field left out has no dataset.
//
// Storage. Every dataset is chunked; a dataset whose complete run holds at
// least kTraceCompressMinBytes is compressed (the shuffle filter, then deflate
// at kTraceDeflateLevel), a smaller one is stored raw: deflate costs more CPU
// than the simulation of a few agents (about 5 us per frame of the paper's
// Sec. VI-B run) and saves a megabyte or two there. TraceWriterOptions::
// deflate_level forces either way. A chunk holds R whole frames of every
// recorded agent, R = min(kTraceMaxChunkFrames, frames of a complete run,
// floor(kTraceChunkBytes / bytes of one frame of the dataset)), R >= 1; e.g.
// p of 3 agents in 2-D: 4096 frames (192 KiB), of 1000 agents: 65 frames
// (1016 KiB), of 10^4 agents: 6 frames. When one frame alone exceeds
// kTraceChunkBytes (p beyond 65536 agents in 2-D), R = 1 and the agent (or z)
// axis is split into equal pieces of at most kTraceChunkBytes. The sink buffers
// each dataset one chunk at a time and writes whole chunks, so its memory
// stays near one chunk per dataset (<= 10 MiB) whatever the run length, and
// HDF5 compresses every chunk once.
//
// Size. The uncompressed size of a run's data is frames x TraceFrameBytes;
// compression only makes the file smaller (deflate is an optional filter: a
// chunk it cannot shrink is stored raw). When the scenario
// gives no simulation.record_every, `run` records every K-th step with the
// smallest K that keeps the uncompressed datasets of all runs of the file
// within kTraceBudgetBytes (DefaultRecordEvery): a 1000-agent, 60 s trace at
// dt = 1 ms stays under 200 MB however it compresses, while the paper's
// scenarios (1-3 agents, 12-15 s) keep K = 1.
#ifndef SAFEQP_IO_TRACE_WRITER_H_
#define SAFEQP_IO_TRACE_WRITER_H_

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/io/h5_writer.h"

namespace safeqp {

/// Target (and, but for one element, upper bound) of a chunk's size, bytes.
constexpr std::uint64_t kTraceChunkBytes = std::uint64_t{1} << 20;
/// Most frames in one chunk (bounds what a reader of one instant decompresses).
constexpr std::uint64_t kTraceMaxChunkFrames = 4096;
/// zlib level of the trace datasets: 4 compresses within a few percent of 9
/// at a fraction of its CPU time.
constexpr int kTraceDeflateLevel = 4;
/// TraceWriterOptions::deflate_level: compress the datasets of at least
/// kTraceCompressMinBytes (file comment).
constexpr int kTraceDeflateAuto = -1;
/// Expected bytes of a dataset from which kTraceDeflateAuto compresses it.
constexpr std::uint64_t kTraceCompressMinBytes = std::uint64_t{4} << 20;
/// Uncompressed bytes the automatic decimation allows for all runs of one
/// trace file (128 MiB = 134 MB).
constexpr std::uint64_t kTraceBudgetBytes = std::uint64_t{128} << 20;

/// Writes the file-level attributes of a trace file and /obstacles
/// (num_obstacles x dim, m; attribute names).
void WriteTraceHeader(H5Writer* file, const std::string& scenario_name, const std::string& text,
                      const std::string& source, const std::vector<std::string>& runs,
                      const SimWorld& world);

/// The `units` attribute of trace dataset `name` (a field name, "t" or
/// "min_distance"): s, m or m/s; "1" for d, status, active and z (whose
/// states have the units of the model's own state vector).
std::string TraceFieldUnits(const std::string& name);

/// Writes every metric of `summary` as attributes of `group`.
void WriteMetricAttrs(H5Writer* file, const std::string& group, const RunSummary& summary);

/// How H5TraceSink writes a run. Plain value type.
struct TraceWriterOptions {
  OutputConfig output;             ///< Fields and agents recorded (agent indices < num_agents).
  bool record_every_auto = false;  ///< Stored as attribute record_every_auto.
  /// kTraceDeflateAuto, or 1..9 for every dataset, or 0 for none.
  int deflate_level = kTraceDeflateAuto;
  std::uint64_t chunk_bytes = kTraceChunkBytes;  ///< >= 1.
};

/// A TraceSink writing one run group into an open H5Writer, in the layout
/// above. Not thread-safe (one sink per run; see H5Writer).
class H5TraceSink final : public TraceSink {
 public:
  /// `filter` describes the run's filter (stored as attributes).
  H5TraceSink(H5Writer* file, const FilterParams& filter,
              const TraceWriterOptions& options = TraceWriterOptions());
  void Begin(const TraceInfo& info) override;
  /// False when the file failed or options.output names an agent the run lacks.
  bool Record(const TraceFrame& frame) override;
  void End(const RunSummary& summary) override;

 private:
  /// One dataset: its stream and the frames buffered for its next chunk.
  struct Column {
    int stream = -1;
    std::size_t frame_bytes = 0;   ///< Bytes of one frame.
    std::uint64_t chunk_rows = 1;  ///< Frames per chunk (= per write).
    std::uint64_t buffered = 0;    ///< Frames in `buffer`.
    std::vector<unsigned char> buffer;
  };
  /// Opens a column of `inner` dims and element size `elem_bytes`.
  void Open(Column* c, const std::string& name, H5Writer::Type type,
            const std::vector<std::uint64_t>& inner, std::size_t elem_bytes);
  /// Appends the recorded agents' entries of a per-agent array with
  /// `per_agent` elements of `elem_bytes` each.
  void Gather(Column* c, const void* data, std::size_t per_agent, std::size_t elem_bytes);
  /// Appends one frame's worth of bytes; writes the chunk when it is full.
  void Push(Column* c, const void* data, std::size_t bytes);
  void Flush(Column* c);

  H5Writer* file_;
  FilterParams filter_;
  TraceWriterOptions options_;
  TraceInfo info_;
  std::string group_;
  bool bad_selection_ = false;
  /// Recorded agents as half-open index ranges [first, second), and the same
  /// ranges in z's state offsets.
  std::vector<std::pair<int, int>> agent_ranges_, state_ranges_;
  std::uint64_t recorded_state_ = 0;
  Column t_, min_;
  std::array<Column, kNumTraceFields> fields_;
};

/// Writes a run kept in memory as one run group of `file`, exactly as an
/// H5TraceSink(file, filter, options) given the run's frames while it ran
/// (Begin, every frame of `memory`, End(summary)). False when a frame could
/// not be recorded (H5TraceSink::Record); the file's own failure shows in
/// its Commit().
bool WriteMemoryTrace(H5Writer* file, const FilterParams& filter, const TraceWriterOptions& options,
                      const MemorySink& memory, const RunSummary& summary);

/// The per-frame content of one run's trace, as the size estimates see it.
struct TraceShape {
  int dim = 2;
  std::uint64_t agents = 0;                    ///< Recorded agents.
  std::uint64_t state = 0;                     ///< Actuation states of the recorded agents, summed.
  std::array<bool, kNumTraceFields> fields{};  ///< As OutputConfig::fields.
};

/// The shape `s`'s runs record (s.output; state sizes from
/// ActuationSpec::StateDim). Cheap: builds no model. Requires a valid scenario.
TraceShape RecordedShape(const Scenario& s);

/// Uncompressed bytes of one frame of one run: 8 (t) + per recorded agent
/// 8 n for each of p, v, v_star, v_c, 8 for d, 1 for status, 16 for active,
/// + 8 per recorded state (z) + 8 (min_distance), each only when recorded.
std::uint64_t TraceFrameBytes(const TraceShape& shape);

/// Frames of a complete run of `steps` steps decimated by `record_every`
/// (>= 1): ceil(steps / record_every) + 1.
std::uint64_t TraceFrames(long steps, int record_every);

/// Uncompressed bytes of the data of `runs` complete runs. The file holds at
/// most one chunk per dataset more (HDF5 stores whole chunks; the last may be
/// partly filled, which compressed costs next to nothing) and a few kB of
/// attributes and metadata per run.
std::uint64_t EstimateTraceBytes(const TraceShape& shape, long steps, int record_every, int runs);

/// The smallest decimation K >= 1 with EstimateTraceBytes(shape, steps, K,
/// runs) <= budget. When even the fewest frames (the first and the last)
/// exceed it, returns the K giving those (max(steps, 1)).
int DefaultRecordEvery(const TraceShape& shape, long steps, int runs,
                       std::uint64_t budget = kTraceBudgetBytes);

/// The decimation `run` uses for `s` with `runs` runs: DefaultRecordEvery when
/// s.record_every_auto, else s.simulation.record_every. Requires a valid
/// scenario.
int ResolveRecordEvery(const Scenario& s, int runs);

}  // namespace safeqp

#endif  // SAFEQP_IO_TRACE_WRITER_H_
