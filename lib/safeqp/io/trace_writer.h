// HDF5 trace of simulation runs (the layout `safeqp run` documents).
//
//   /                        attrs: safeqp_version, scenario_name, scenario (text), source,
//                            units ("SI: m, s, m/s"), runs (names of the run groups)
//   /obstacles               (obstacles, n) m; attr names
//   /<run>/t                 (T)             s
//   /<run>/p, v, v_star, v_c (T, agents, n)  m, m/s
//   /<run>/d                 (T, agents)     relaxation parameter d_i
//   /<run>/status            (T, agents)     FilterStatus: 0 ok, 1 infeasible, 2 braking,
//                                            3 singular, 4 solver_failure
//   /<run>/active            (T, agents, 4)  active QP rows (-1 padded)
//   /<run>/z                 (T, total)      actuation states, concatenated per agent
//   /<run>/min_distance      (T)             smallest pair distance at t, m
//   /<run> attrs             agent_names, state_offsets, filter type and parameters,
//                            and every metric of `run --json` (per-agent metrics as arrays)
// Frames are buffered `chunk` at a time and streamed to chunked, compressed
// datasets, so memory stays bounded whatever the run length.
#ifndef SAFEQP_IO_TRACE_WRITER_H_
#define SAFEQP_IO_TRACE_WRITER_H_

#include <string>
#include <vector>

#include "safeqp/core/simulator.h"
#include "safeqp/io/h5_writer.h"

namespace safeqp {

/// Writes the file-level attributes of a trace file and /obstacles
/// (num_obstacles x dim, m; attribute names).
void WriteTraceHeader(H5Writer* file, const std::string& scenario_name, const std::string& text,
                      const std::string& source, const std::vector<std::string>& runs,
                      const SimWorld& world);

/// Writes every metric of `summary` as attributes of `group`.
void WriteMetricAttrs(H5Writer* file, const std::string& group, const RunSummary& summary);

/// A TraceSink writing one run group into an open H5Writer.
class H5TraceSink final : public TraceSink {
 public:
  /// `filter` describes the run's filter (stored as attributes).
  H5TraceSink(H5Writer* file, const FilterParams& filter, int chunk = 2048);
  void Begin(const TraceInfo& info) override;
  bool Record(const TraceFrame& frame) override;
  void End(const RunSummary& summary) override;

 private:
  void Flush();

  H5Writer* file_;
  FilterParams filter_;
  int chunk_;
  TraceInfo info_;
  std::string group_;
  int s_t_ = -1, s_p_ = -1, s_v_ = -1, s_vs_ = -1, s_vc_ = -1, s_d_ = -1, s_status_ = -1,
      s_active_ = -1, s_z_ = -1, s_min_ = -1;
  int buffered_ = 0;
  std::vector<double> t_, p_, v_, vs_, vc_, d_, z_, min_;
  std::vector<std::int8_t> status_;
  std::vector<std::int32_t> active_;
};

}  // namespace safeqp

#endif  // SAFEQP_IO_TRACE_WRITER_H_
