#include "safeqp/io/trace_writer.h"

#include <algorithm>
#include <limits>

#include "safeqp/core/version.h"

namespace safeqp {

void WriteTraceHeader(H5Writer* file, const std::string& scenario_name, const std::string& text,
                      const std::string& source, const std::vector<std::string>& runs,
                      const SimWorld& world) {
  file->Attr("/", "safeqp_version", std::string(kVersion));
  file->Attr("/", "scenario_name", scenario_name);
  file->Attr("/", "scenario", text);
  file->Attr("/", "source", source);
  file->Attr("/", "units", std::string("SI: m, s, m/s"));
  file->Attr("/", "runs", runs);
  const std::uint64_t no = world.num_obstacles();
  file->Write("/obstacles", {no, static_cast<std::uint64_t>(world.dim)}, world.obstacles.data());
  file->Units("/obstacles", "m");
  file->Attr("/obstacles", "names", world.obstacle_names);
}

namespace {

class AttrVisitor final : public MetricVisitor {
 public:
  AttrVisitor(H5Writer* f, const std::string& g) : f_(f), g_(g) {}
  void Scalar(const char* name, double value) override { f_->Attr(g_, name, value); }
  void Integer(const char* name, long value) override {
    f_->Attr(g_, name, static_cast<std::int64_t>(value));
  }
  void Boolean(const char* name, bool value) override {
    f_->Attr(g_, name, static_cast<std::int64_t>(value ? 1 : 0));
  }
  void Text(const char* name, const std::string& value) override { f_->Attr(g_, name, value); }
  void PerAgent(const char* name, const std::vector<double>& value) override {
    f_->Attr(g_, name, value);
  }

 private:
  H5Writer* f_;
  std::string g_;
};

}  // namespace

void WriteMetricAttrs(H5Writer* file, const std::string& group, const RunSummary& summary) {
  AttrVisitor v(file, group);
  VisitMetrics(summary, &v);
}

std::string TraceFieldUnits(const std::string& name) {
  if (name == "t") return "s";
  TraceField f{};
  if (StringToEnum(TraceFieldNames(), name, &f)) {
    switch (f) {
      case TraceField::kP:
      case TraceField::kMinDistance:
        return "m";
      case TraceField::kV:
      case TraceField::kVStar:
      case TraceField::kVC:
        return "m/s";
      case TraceField::kD:
      case TraceField::kStatus:
      case TraceField::kActive:
      case TraceField::kZ:
        break;
    }
  }
  return "1";  // d, status, active, and z (states of any unit: the model's).
}

H5TraceSink::H5TraceSink(H5Writer* file, const FilterParams& filter,
                         const TraceWriterOptions& options)
    : file_(file), filter_(filter), options_(options) {}

void H5TraceSink::Open(Column* c, const std::string& name, H5Writer::Type type,
                       const std::vector<std::uint64_t>& inner, std::size_t elem_bytes) {
  std::uint64_t elems = 1;
  for (std::uint64_t d : inner) elems *= d;
  c->frame_bytes = static_cast<std::size_t>(elems * elem_bytes);
  const std::uint64_t budget = std::max<std::uint64_t>(options_.chunk_bytes, 1);
  const std::uint64_t frames = std::max<long>(info_.expected_frames, 1);
  std::vector<std::uint64_t> chunk = {1};
  chunk.insert(chunk.end(), inner.begin(), inner.end());
  if (c->frame_bytes <= budget) {
    chunk[0] =
        std::max<std::uint64_t>(1, std::min({kTraceMaxChunkFrames, frames,
                                             budget / std::max<std::size_t>(c->frame_bytes, 1)}));
  } else {
    // One frame is too big for a chunk: split the first inner axis (agents,
    // or z's states) into equal pieces within the budget.
    std::uint64_t per_row = elem_bytes;
    for (std::size_t k = 1; k < inner.size(); ++k) per_row *= inner[k];
    const std::uint64_t most = std::max<std::uint64_t>(1, budget / per_row);
    const std::uint64_t pieces = (inner[0] + most - 1) / most;
    chunk[1] = (inner[0] + pieces - 1) / pieces;
  }
  c->chunk_rows = chunk[0];
  c->buffered = 0;
  c->buffer.clear();
  c->buffer.reserve(c->chunk_rows * c->frame_bytes);
  int level = options_.deflate_level;
  if (level == kTraceDeflateAuto) {
    level = frames * c->frame_bytes >= kTraceCompressMinBytes ? kTraceDeflateLevel : 0;
  }
  c->stream = file_->OpenStream(group_ + "/" + name, type, inner, chunk, level);
  file_->Units(group_ + "/" + name, TraceFieldUnits(name));
}

void H5TraceSink::Begin(const TraceInfo& info) {
  info_ = info;
  group_ = "/" + info.run_name;
  const OutputConfig& out = options_.output;
  // Recorded agents as index ranges, and their states' ranges in z.
  std::vector<int> zoff = {0};
  for (int sd : info.state_dims) zoff.push_back(zoff.back() + sd);
  agent_ranges_.clear();
  state_ranges_.clear();
  std::vector<std::string> names;
  std::vector<std::int64_t> indices;
  std::vector<double> offsets = {0};
  bad_selection_ = false;
  auto add = [&](int i) {
    if (i < 0 || i >= info.num_agents) {
      bad_selection_ = true;
      return;
    }
    if (!agent_ranges_.empty() && agent_ranges_.back().second == i) {
      ++agent_ranges_.back().second;
      state_ranges_.back().second = zoff[i + 1];
    } else {
      agent_ranges_.push_back({i, i + 1});
      state_ranges_.push_back({zoff[i], zoff[i + 1]});
    }
    names.push_back(i < static_cast<int>(info.agent_names.size()) ? info.agent_names[i] : "");
    indices.push_back(i);
    offsets.push_back(offsets.back() + (zoff[i + 1] - zoff[i]));
  };
  if (out.agents.empty()) {
    for (int i = 0; i < info.num_agents; ++i) add(i);
  } else {
    for (int i : out.agents) add(i);
  }
  const std::uint64_t na = indices.size(), n = info.dim;
  recorded_state_ = static_cast<std::uint64_t>(offsets.back());
  file_->Group(group_);
  using T = H5Writer::Type;
  std::vector<std::string> recorded = {"t"};
  Open(&t_, "t", T::kDouble, {}, sizeof(double));
  for (int k = 0; k < kNumTraceFields; ++k) {
    const TraceField f = static_cast<TraceField>(k);
    Column* c = &fields_[k];
    c->stream = -1;
    if (!out.Records(f)) continue;
    const std::string name = ToString(f);
    switch (f) {
      case TraceField::kP:
      case TraceField::kV:
      case TraceField::kVStar:
      case TraceField::kVC:
        Open(c, name, T::kDouble, {na, n}, sizeof(double));
        break;
      case TraceField::kD:
        Open(c, name, T::kDouble, {na}, sizeof(double));
        break;
      case TraceField::kStatus:
        Open(c, name, T::kInt8, {na}, sizeof(std::int8_t));
        break;
      case TraceField::kActive:
        Open(c, name, T::kInt32, {na, static_cast<std::uint64_t>(kMaxQpVars)},
             sizeof(std::int32_t));
        break;
      case TraceField::kZ:
        if (recorded_state_ == 0) continue;  // No states: no dataset.
        Open(c, name, T::kDouble, {recorded_state_}, sizeof(double));
        break;
      case TraceField::kMinDistance:
        Open(c, name, T::kDouble, {}, sizeof(double));
        break;
    }
    recorded.push_back(name);
  }
  file_->Attr(group_, "agent_names", names);
  file_->Attr(group_, "recorded_agents", indices);
  file_->Attr(group_, "num_agents", static_cast<std::int64_t>(info.num_agents));
  file_->Attr(group_, "recorded_fields", recorded);
  file_->Attr(group_, "state_offsets", offsets);
  file_->Attr(group_, "filter_type", std::string(ToString(filter_.type)));
  file_->Attr(group_, "D", filter_.barrier.D);
  file_->Attr(group_, "D_s", filter_.barrier.D_s);
  file_->Attr(group_, "alpha_c", filter_.barrier.alpha_c);
  if (filter_.type != FilterType::kConventional) file_->Attr(group_, "delta", filter_.delta);
  if (filter_.type == FilterType::kRprf) {
    file_->Attr(group_, "n_p", static_cast<std::int64_t>(filter_.n_p));
    file_->Attr(group_, "c_K", filter_.c_K);
    file_->Attr(group_, "c_P", filter_.c_P);
  }
  file_->Attr(group_, "record_every", static_cast<std::int64_t>(info.record_every));
  file_->Attr(group_, "record_every_auto",
              static_cast<std::int64_t>(options_.record_every_auto ? 1 : 0));
}

void H5TraceSink::Push(Column* c, const void* data, std::size_t bytes) {
  const auto* b = static_cast<const unsigned char*>(data);
  c->buffer.insert(c->buffer.end(), b, b + bytes);
}

void H5TraceSink::Gather(Column* c, const void* data, std::size_t per_agent,
                         std::size_t elem_bytes) {
  const auto* b = static_cast<const unsigned char*>(data);
  const std::size_t stride = per_agent * elem_bytes;
  for (const auto& [first, last] : agent_ranges_) {
    Push(c, b + first * stride, (last - first) * stride);
  }
}

void H5TraceSink::Flush(Column* c) {
  if (c->stream < 0 || c->buffered == 0) return;
  file_->AppendRows(c->stream, c->buffered, c->buffer.data());
  c->buffer.clear();
  c->buffered = 0;
}

bool H5TraceSink::Record(const TraceFrame& f) {
  if (bad_selection_) return false;
  const std::size_t n = info_.dim, db = sizeof(double);
  auto done = [&](Column* c) {
    if (++c->buffered >= c->chunk_rows) Flush(c);
  };
  Push(&t_, &f.t, db);
  done(&t_);
  for (int k = 0; k < kNumTraceFields; ++k) {
    Column* c = &fields_[k];
    if (c->stream < 0) continue;
    switch (static_cast<TraceField>(k)) {
      case TraceField::kP:
        Gather(c, f.p, n, db);
        break;
      case TraceField::kV:
        Gather(c, f.v, n, db);
        break;
      case TraceField::kVStar:
        Gather(c, f.v_star, n, db);
        break;
      case TraceField::kVC:
        Gather(c, f.v_c, n, db);
        break;
      case TraceField::kD:
        Gather(c, f.d, 1, db);
        break;
      case TraceField::kStatus:
        Gather(c, f.status, 1, sizeof(std::int8_t));
        break;
      case TraceField::kActive:
        Gather(c, f.active, kMaxQpVars, sizeof(std::int32_t));
        break;
      case TraceField::kZ:
        for (const auto& [first, last] : state_ranges_) {
          Push(c, f.z + first, (last - first) * db);
        }
        break;
      case TraceField::kMinDistance:
        Push(c, &f.min_distance, db);
        break;
    }
    done(c);
  }
  return file_->ok();
}

void H5TraceSink::End(const RunSummary& summary) {
  Flush(&t_);
  for (Column& c : fields_) Flush(&c);
  WriteMetricAttrs(file_, group_, summary);
}

bool WriteMemoryTrace(H5Writer* file, const FilterParams& filter, const TraceWriterOptions& options,
                      const MemorySink& memory, const RunSummary& summary) {
  H5TraceSink sink(file, filter, options);
  sink.Begin(memory.info);
  const std::size_t na = static_cast<std::size_t>(memory.info.num_agents);
  const std::size_t n = static_cast<std::size_t>(memory.info.dim);
  const std::size_t state = static_cast<std::size_t>(memory.info.total_state);
  bool ok = true;
  for (std::size_t k = 0; k < memory.t.size(); ++k) {
    TraceFrame f;
    f.t = memory.t[k];
    f.p = &memory.p[k * na * n];
    f.v = &memory.v[k * na * n];
    f.v_star = &memory.v_star[k * na * n];
    f.v_c = &memory.v_c[k * na * n];
    f.d = &memory.d[k * na];
    f.status = &memory.status[k * na];
    f.active = &memory.active[k * na * kMaxQpVars];
    f.z = memory.z.data() + k * state;
    f.min_distance = memory.min_distance[k];
    ok = sink.Record(f) && ok;
  }
  sink.End(summary);
  return ok;
}

TraceShape RecordedShape(const Scenario& s) {
  TraceShape shape;
  shape.dim = s.dimension;
  shape.fields = s.output.fields;
  auto states = [](const AgentSpec& a) {
    return static_cast<std::uint64_t>(a.actuation.StateDim());
  };
  if (s.output.agents.empty()) {
    shape.agents = s.agents.size();
    for (const AgentSpec& a : s.agents) shape.state += states(a);
  } else {
    shape.agents = s.output.agents.size();
    for (int i : s.output.agents) shape.state += states(s.agents[i]);
  }
  return shape;
}

std::uint64_t TraceFrameBytes(const TraceShape& shape) {
  const std::uint64_t na = shape.agents, n = static_cast<std::uint64_t>(shape.dim);
  auto has = [&](TraceField f) { return shape.fields[static_cast<int>(f)]; };
  std::uint64_t b = 8;  // t
  for (TraceField f : {TraceField::kP, TraceField::kV, TraceField::kVStar, TraceField::kVC}) {
    if (has(f)) b += 8 * n * na;
  }
  if (has(TraceField::kD)) b += 8 * na;
  if (has(TraceField::kStatus)) b += na;
  if (has(TraceField::kActive)) b += 4 * kMaxQpVars * na;
  if (has(TraceField::kZ)) b += 8 * shape.state;
  if (has(TraceField::kMinDistance)) b += 8;
  return b;
}

std::uint64_t TraceFrames(long steps, int record_every) {
  const std::uint64_t s = steps > 0 ? static_cast<std::uint64_t>(steps) : 0;
  const std::uint64_t k = static_cast<std::uint64_t>(std::max(record_every, 1));
  return (s + k - 1) / k + 1;
}

std::uint64_t EstimateTraceBytes(const TraceShape& shape, long steps, int record_every, int runs) {
  return TraceFrames(steps, record_every) * TraceFrameBytes(shape) *
         static_cast<std::uint64_t>(std::max(runs, 0));
}

int DefaultRecordEvery(const TraceShape& shape, long steps, int runs, std::uint64_t budget) {
  const std::uint64_t s = steps > 0 ? static_cast<std::uint64_t>(steps) : 0;
  const std::uint64_t per_frame =
      TraceFrameBytes(shape) * static_cast<std::uint64_t>(std::max(runs, 1));
  const std::uint64_t fewest = s > 0 ? s : 1;  // K giving the fewest frames (2, or 1 when s = 0)
  const std::uint64_t max_frames = budget / per_frame;
  // TraceFrames = ceil(s / K) + 1 <= max_frames  <=>  K >= ceil(s / (max_frames - 1)).
  std::uint64_t k = fewest;
  if (max_frames >= 2) k = std::max<std::uint64_t>(1, (s + (max_frames - 2)) / (max_frames - 1));
  k = std::min(k, fewest);
  return static_cast<int>(std::min<std::uint64_t>(k, std::numeric_limits<int>::max()));
}

int ResolveRecordEvery(const Scenario& s, int runs) {
  if (!s.record_every_auto) return s.simulation.record_every;
  return DefaultRecordEvery(RecordedShape(s), s.simulation.Steps(), runs);
}

}  // namespace safeqp
