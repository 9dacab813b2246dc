#include "safeqp/io/trace_writer.h"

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

H5TraceSink::H5TraceSink(H5Writer* file, const FilterParams& filter, int chunk)
    : file_(file), filter_(filter), chunk_(chunk) {}

void H5TraceSink::Begin(const TraceInfo& info) {
  info_ = info;
  group_ = "/" + info.run_name;
  const std::uint64_t na = info.num_agents, n = info.dim, c = chunk_;
  file_->Group(group_);
  using T = H5Writer::Type;
  s_t_ = file_->OpenStream(group_ + "/t", T::kDouble, {}, c);
  s_p_ = file_->OpenStream(group_ + "/p", T::kDouble, {na, n}, c);
  s_v_ = file_->OpenStream(group_ + "/v", T::kDouble, {na, n}, c);
  s_vs_ = file_->OpenStream(group_ + "/v_star", T::kDouble, {na, n}, c);
  s_vc_ = file_->OpenStream(group_ + "/v_c", T::kDouble, {na, n}, c);
  s_d_ = file_->OpenStream(group_ + "/d", T::kDouble, {na}, c);
  s_status_ = file_->OpenStream(group_ + "/status", T::kInt8, {na}, c);
  s_active_ = file_->OpenStream(group_ + "/active", T::kInt32, {na, kMaxQpVars}, c);
  if (info.total_state > 0) {
    s_z_ = file_->OpenStream(group_ + "/z", T::kDouble,
                             {static_cast<std::uint64_t>(info.total_state)}, c);
  }
  s_min_ = file_->OpenStream(group_ + "/min_distance", T::kDouble, {}, c);
  file_->Attr(group_, "agent_names", info.agent_names);
  std::vector<double> offsets;
  int off = 0;
  for (int sd : info.state_dims) {
    offsets.push_back(off);
    off += sd;
  }
  offsets.push_back(off);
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
  const size_t frames = chunk_;
  t_.reserve(frames);
  p_.reserve(frames * na * n);
  v_.reserve(frames * na * n);
  vs_.reserve(frames * na * n);
  vc_.reserve(frames * na * n);
  d_.reserve(frames * na);
  z_.reserve(frames * info.total_state);
  min_.reserve(frames);
  status_.reserve(frames * na);
  active_.reserve(frames * na * kMaxQpVars);
}

bool H5TraceSink::Record(const TraceFrame& f) {
  const int na = info_.num_agents, n = info_.dim;
  t_.push_back(f.t);
  p_.insert(p_.end(), f.p, f.p + na * n);
  v_.insert(v_.end(), f.v, f.v + na * n);
  vs_.insert(vs_.end(), f.v_star, f.v_star + na * n);
  vc_.insert(vc_.end(), f.v_c, f.v_c + na * n);
  d_.insert(d_.end(), f.d, f.d + na);
  z_.insert(z_.end(), f.z, f.z + info_.total_state);
  min_.push_back(f.min_distance);
  status_.insert(status_.end(), f.status, f.status + na);
  active_.insert(active_.end(), f.active, f.active + na * kMaxQpVars);
  if (++buffered_ >= chunk_) Flush();
  return file_->ok();
}

void H5TraceSink::Flush() {
  if (buffered_ == 0) return;
  const std::uint64_t r = buffered_;
  file_->AppendRows(s_t_, r, t_.data());
  file_->AppendRows(s_p_, r, p_.data());
  file_->AppendRows(s_v_, r, v_.data());
  file_->AppendRows(s_vs_, r, vs_.data());
  file_->AppendRows(s_vc_, r, vc_.data());
  file_->AppendRows(s_d_, r, d_.data());
  file_->AppendRows(s_status_, r, status_.data());
  file_->AppendRows(s_active_, r, active_.data());
  if (info_.total_state > 0) file_->AppendRows(s_z_, r, z_.data());
  file_->AppendRows(s_min_, r, min_.data());
  t_.clear(), p_.clear(), v_.clear(), vs_.clear(), vc_.clear(), d_.clear(), z_.clear(),
      min_.clear(), status_.clear(), active_.clear();
  buffered_ = 0;
}

void H5TraceSink::End(const RunSummary& summary) {
  Flush();
  WriteMetricAttrs(file_, group_, summary);
}

}  // namespace safeqp
