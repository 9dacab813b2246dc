// Traces that fit on a disk (io/trace_writer.h, io/run_plan.h, `output:` in
// the scenario loader):
//   - every trace dataset is chunked and passes the shuffle and deflate
//     filters (read back from the dataset creation property list);
//   - output.fields / output.agents write exactly the selected data, equal to
//     the MemorySink of the same run (the independent reference), and say so
//     in attributes;
//   - the automatic decimation is the smallest K within the budget (checked
//     against a brute-force search), 1 for the paper's scenarios;
//   - bad `output:` input is a located error (one fixture per defect in
//     tests/fixtures/bad_output/, first line naming it), and `run` refuses a
//     trace that cannot fit on the disk before simulating.
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/core/actuation.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/run_plan.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/trace_writer.h"

namespace {

using Catch::Matchers::Contains;
using safeqp::LoadMessage;
using safeqp::LoadResult;
using safeqp::MemorySink;
using safeqp::Scenario;
using safeqp::TraceField;
using safeqp::TraceShape;

// --- HDF5 reading (the C API, independent of the writer) ---------------------

/// Opens `path` read-only; closes on destruction.
class H5File {
 public:
  explicit H5File(const std::string& path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  }
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  bool Has(const std::string& object) const {
    return H5Lexists(id, object.c_str(), H5P_DEFAULT) > 0;
  }
  hid_t id = -1;
};

std::vector<hsize_t> Shape(const H5File& f, const std::string& name) {
  const hid_t set = H5Dopen2(f.id, name.c_str(), H5P_DEFAULT);
  REQUIRE(set >= 0);
  const hid_t space = H5Dget_space(set);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  H5Sclose(space);
  H5Dclose(set);
  return dims;
}

template <typename T>
std::vector<T> Read(const H5File& f, const std::string& name, hid_t type) {
  std::vector<hsize_t> dims = Shape(f, name);
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  std::vector<T> out(n);
  const hid_t set = H5Dopen2(f.id, name.c_str(), H5P_DEFAULT);
  if (n > 0) REQUIRE(H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) >= 0);
  H5Dclose(set);
  return out;
}

std::vector<double> ReadDoubles(const H5File& f, const std::string& name) {
  return Read<double>(f, name, H5T_NATIVE_DOUBLE);
}

std::vector<std::int64_t> IntsAttr(const H5File& f, const std::string& object,
                                   const std::string& name) {
  const hid_t a = H5Aopen_by_name(f.id, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(a >= 0);
  const hid_t space = H5Aget_space(a);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<std::int64_t> out(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  if (!out.empty()) REQUIRE(H5Aread(a, H5T_NATIVE_INT64, out.data()) >= 0);
  H5Sclose(space);
  H5Aclose(a);
  return out;
}

/// A fixed-length string attribute (one string, or a list).
std::vector<std::string> StringsAttr(const H5File& f, const std::string& object,
                                     const std::string& name) {
  const hid_t a = H5Aopen_by_name(f.id, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(a >= 0);
  const hid_t type = H5Aget_type(a);
  const std::size_t width = H5Tget_size(type);
  const hid_t space = H5Aget_space(a);
  const hssize_t n = std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 0);
  if (H5Tis_variable_str(type) > 0) {  // One text (variable-length UTF-8).
    std::vector<char*> chars(static_cast<std::size_t>(n), nullptr);
    if (n > 0) REQUIRE(H5Aread(a, type, chars.data()) >= 0);
    std::vector<std::string> out;
    for (char* c : chars) {
      out.push_back(c != nullptr ? c : "");
      H5free_memory(c);
    }
    H5Sclose(space);
    H5Tclose(type);
    H5Aclose(a);
    return out;
  }
  std::vector<char> buf(width * static_cast<std::size_t>(n));
  if (n > 0) REQUIRE(H5Aread(a, type, buf.data()) >= 0);
  std::vector<std::string> out;
  for (hssize_t i = 0; i < n; ++i) {
    std::string s(&buf[static_cast<std::size_t>(i) * width], width);
    out.push_back(s.substr(0, s.find('\0')));
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return out;
}

/// How a dataset is stored.
struct Storage {
  bool chunked = false;
  std::vector<hsize_t> chunk;
  std::vector<H5Z_filter_t> filters;
  unsigned deflate_level = 0;
  std::uint64_t element_bytes = 0;
};

Storage StorageOf(const H5File& f, const std::string& name) {
  Storage s;
  const hid_t set = H5Dopen2(f.id, name.c_str(), H5P_DEFAULT);
  REQUIRE(set >= 0);
  const hid_t dcpl = H5Dget_create_plist(set);
  s.chunked = H5Pget_layout(dcpl) == H5D_CHUNKED;
  if (s.chunked) {
    s.chunk.resize(8);
    s.chunk.resize(static_cast<std::size_t>(H5Pget_chunk(dcpl, 8, s.chunk.data())));
  }
  const int nf = H5Pget_nfilters(dcpl);
  for (int k = 0; k < nf; ++k) {
    unsigned flags = 0, cd[8] = {0};
    std::size_t ncd = 8;
    char fname[64];
    unsigned config = 0;
    const H5Z_filter_t id = H5Pget_filter2(dcpl, static_cast<unsigned>(k), &flags, &ncd, cd,
                                           sizeof fname, fname, &config);
    s.filters.push_back(id);
    if (id == H5Z_FILTER_DEFLATE && ncd > 0) s.deflate_level = cd[0];
  }
  const hid_t type = H5Dget_type(set);
  s.element_bytes = H5Tget_size(type);
  H5Tclose(type);
  H5Pclose(dcpl);
  H5Dclose(set);
  return s;
}

// --- Runs ------------------------------------------------------------------

/// A temporary file path removed on destruction.
class TempFile {
 public:
  explicit TempFile(const std::string& stem)
      : path_((fs::temp_directory_path() /
               (stem + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) + ".h5"))
                  .string()) {}
  ~TempFile() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::string path_;
};

/// Four agents with 0, 2, 2 and 0 actuation states (ideal, first_order,
/// saturated_lag, ideal) crossing near each other, so that every field moves.
const std::string kFourAgents = R"(name: four
safety: {D: 0.3, D_s: 0.4}
obstacles:
  - {name: o1, position: [1, 0.6]}
agents:
  - {name: a1, position: [0, 0], command: {type: constant, velocity: [1, 0]}}
  - name: a2
    position: [2, 0.1]
    command: {type: constant, velocity: [-1, 0]}
    actuation: {type: first_order, tau: [0.05, 0.08]}
  - name: a3
    position: [1, 1.5]
    command: {type: goto_goal, goal: [1, -1.5]}
    actuation: {type: saturated_lag, tau: [0.05, 0.05], vmax: [2, 2], amax: [10, 10]}
  - {name: a4, position: [-1, 1], command: {type: constant, velocity: [0.5, -0.5]}}
filters:
  - {name: rp, type: rp}
simulation: {dt: 0.01, duration: 1.23}
)";

Scenario Load(const std::string& text, const std::vector<std::string>& sets = {}) {
  LoadResult r = safeqp::LoadScenarioString(text, "<test>", sets);
  std::string all;
  for (const LoadMessage& m : r.errors) all += m.ToString() + "\n";
  INFO(all);
  REQUIRE(r.ok());
  return r.scenario;
}

/// Simulates filter 0 of `s` into a MemorySink (the reference) and into an
/// H5TraceSink at `path` with `options`; returns the reference.
MemorySink RunBoth(const Scenario& s, const std::string& path,
                   const safeqp::TraceWriterOptions& options) {
  const safeqp::SimWorld world = s.BuildWorld();
  auto filter = safeqp::SafetyFilter::Create(s.filters[0], s.dimension);
  MemorySink mem;
  safeqp::Simulate(world, *filter, s.simulation, &mem);
  safeqp::H5Writer out(path);
  safeqp::WriteTraceHeader(&out, s.name, s.text, s.source_path, {s.filters[0].name}, world);
  safeqp::H5TraceSink sink(&out, s.filters[0], options);
  const safeqp::RunSummary summary = safeqp::Simulate(world, *filter, s.simulation, &sink);
  REQUIRE(summary.status == safeqp::RunStatus::kCompleted);
  REQUIRE(out.Commit());
  return mem;
}

/// The reference's per-agent array `all` (frames x agents x per_agent)
/// restricted to `agents`.
template <typename T>
std::vector<T> Select(const std::vector<T>& all, std::size_t frames, int num_agents, int per_agent,
                      const std::vector<int>& agents) {
  std::vector<T> out;
  for (std::size_t k = 0; k < frames; ++k) {
    for (int a : agents) {
      const std::size_t at = (k * num_agents + a) * per_agent;
      out.insert(out.end(), all.begin() + at, all.begin() + at + per_agent);
    }
  }
  return out;
}

/// The reference's z restricted to `agents` (state_dims from its TraceInfo).
std::vector<double> SelectStates(const MemorySink& m, const std::vector<int>& agents) {
  std::vector<int> off = {0};
  for (int d : m.info.state_dims) off.push_back(off.back() + d);
  std::vector<double> out;
  for (std::size_t k = 0; k < m.t.size(); ++k) {
    for (int a : agents) {
      const std::size_t base = k * m.info.total_state;
      out.insert(out.end(), m.z.begin() + base + off[a], m.z.begin() + base + off[a + 1]);
    }
  }
  return out;
}

const char* const kAllFields[] = {"p",      "v",      "v_star", "v_c",         "d",
                                  "status", "active", "z",      "min_distance"};

// --- Storage -----------------------------------------------------------------

TEST_CASE("With compression on, every trace dataset is chunked, shuffled and deflated",
          "[trace_output]") {
  const Scenario s = Load(kFourAgents);
  TempFile file("safeqp_trace_storage");
  safeqp::TraceWriterOptions deflate;
  deflate.deflate_level = safeqp::kTraceDeflateLevel;
  const MemorySink mem = RunBoth(s, file.path(), deflate);
  const H5File f(file.path());
  REQUIRE(f.id >= 0);
  const hsize_t frames = mem.t.size();
  for (const std::string name :
       {"t", "p", "v", "v_star", "v_c", "d", "status", "active", "z", "min_distance"}) {
    CAPTURE(name);
    REQUIRE(f.Has("/rp/" + name));
    const Storage st = StorageOf(f, "/rp/" + name);
    const std::vector<hsize_t> shape = Shape(f, "/rp/" + name);
    REQUIRE(st.chunked);
    REQUIRE(st.chunk.size() == shape.size());
    // Chunks of whole frames: every inner axis in full.
    for (std::size_t k = 1; k < shape.size(); ++k) CHECK(st.chunk[k] == shape[k]);
    // A short run fits one chunk; no chunk exceeds the budget.
    CHECK(st.chunk[0] == std::min<hsize_t>(frames, safeqp::kTraceMaxChunkFrames));
    hsize_t bytes = st.element_bytes;
    for (hsize_t c : st.chunk) bytes *= c;
    CHECK(bytes <= safeqp::kTraceChunkBytes);
    REQUIRE(st.filters.size() == 2);
    CHECK(st.filters[0] == H5Z_FILTER_SHUFFLE);
    CHECK(st.filters[1] == H5Z_FILTER_DEFLATE);
    CHECK(st.deflate_level == static_cast<unsigned>(safeqp::kTraceDeflateLevel));
  }
  // Compression took effect: v_c (constant commands) is stored in a fraction
  // of its raw size.
  const hid_t set = H5Dopen2(f.id, "/rp/v_c", H5P_DEFAULT);
  const hsize_t stored = H5Dget_storage_size(set);
  H5Dclose(set);
  CHECK(stored * 4 < frames * 4 * 2 * sizeof(double));
}

TEST_CASE("Chunks hold as many whole frames as the chunk budget allows", "[trace_output]") {
  Scenario s = Load(kFourAgents);
  TempFile file("safeqp_trace_chunks");
  safeqp::TraceWriterOptions options;
  options.chunk_bytes = 1000;  // p: 64 B per frame -> 15 frames per chunk
  const MemorySink mem = RunBoth(s, file.path(), options);
  const H5File f(file.path());
  CHECK(StorageOf(f, "/rp/p").chunk == std::vector<hsize_t>{15, 4, 2});
  CHECK(StorageOf(f, "/rp/t").chunk == std::vector<hsize_t>{124});  // all 124 frames
  CHECK(StorageOf(f, "/rp/status").chunk == std::vector<hsize_t>{124, 4});
  CHECK(ReadDoubles(f, "/rp/p") == mem.p);  // 124 frames = 8 full chunks + 4 frames
}

TEST_CASE("A frame larger than the chunk budget splits the agent axis in equal pieces",
          "[trace_output]") {
  Scenario s = Load(kFourAgents);
  // p: 64 B per frame, 16 B per agent. 40 B: 2 agents a chunk; 50 B: at most
  // 3, and 2 + 2 rather than 3 + 1.
  for (const std::uint64_t budget : {40, 50}) {
    CAPTURE(budget);
    TempFile file("safeqp_trace_split");
    safeqp::TraceWriterOptions options;
    options.chunk_bytes = budget;
    const MemorySink mem = RunBoth(s, file.path(), options);
    const H5File f(file.path());
    CHECK(StorageOf(f, "/rp/p").chunk == std::vector<hsize_t>{1, 2, 2});
    CHECK(StorageOf(f, "/rp/active").chunk == std::vector<hsize_t>{1, 2, 4});
    CHECK(StorageOf(f, "/rp/z").chunk == std::vector<hsize_t>{1, 4});  // 32 B: whole frames
    CHECK(StorageOf(f, "/rp/t").chunk == std::vector<hsize_t>{budget / 8});
    CHECK(ReadDoubles(f, "/rp/p") == mem.p);
    CHECK(ReadDoubles(f, "/rp/z") == mem.z);
    CHECK(Read<std::int32_t>(f, "/rp/active", H5T_NATIVE_INT32) == mem.active);
  }
}

// --- Selection ----------------------------------------------------------------

TEST_CASE("By default the trace holds every field of every agent, equal to the MemorySink",
          "[trace_output]") {
  const Scenario s = Load(kFourAgents);
  CHECK(s.record_every_auto);
  TempFile file("safeqp_trace_all");
  const MemorySink m = RunBoth(s, file.path(), safeqp::TraceWriterOptions());
  const H5File f(file.path());
  CHECK(ReadDoubles(f, "/rp/t") == m.t);
  CHECK(ReadDoubles(f, "/rp/p") == m.p);
  CHECK(ReadDoubles(f, "/rp/v") == m.v);
  CHECK(ReadDoubles(f, "/rp/v_star") == m.v_star);
  CHECK(ReadDoubles(f, "/rp/v_c") == m.v_c);
  CHECK(ReadDoubles(f, "/rp/d") == m.d);
  CHECK(Read<std::int8_t>(f, "/rp/status", H5T_NATIVE_INT8) == m.status);
  CHECK(Read<std::int32_t>(f, "/rp/active", H5T_NATIVE_INT32) == m.active);
  CHECK(ReadDoubles(f, "/rp/z") == m.z);
  CHECK(ReadDoubles(f, "/rp/min_distance") == m.min_distance);
  CHECK(Shape(f, "/rp/p") == std::vector<hsize_t>{m.t.size(), 4, 2});
  CHECK(Shape(f, "/rp/z") == std::vector<hsize_t>{m.t.size(), 4});
  CHECK(StringsAttr(f, "/rp", "recorded_fields") ==
        std::vector<std::string>{"t", "p", "v", "v_star", "v_c", "d", "status", "active", "z",
                                 "min_distance"});
  CHECK(StringsAttr(f, "/rp", "agent_names") == std::vector<std::string>{"a1", "a2", "a3", "a4"});
  CHECK(IntsAttr(f, "/rp", "recorded_agents") == std::vector<std::int64_t>{0, 1, 2, 3});
  CHECK(IntsAttr(f, "/rp", "num_agents") == std::vector<std::int64_t>{4});
  CHECK(ReadDoubles(f, "/rp/t").size() == safeqp::TraceFrames(s.simulation.Steps(), 1));
}

TEST_CASE("output.fields and output.agents record exactly the selection", "[trace_output]") {
  const Scenario s = Load(kFourAgents +
                          "output:\n  fields: [d, z, p, status]\n"
                          "  agents: [a3, a2, a4]\n");
  REQUIRE(s.output.agents == std::vector<int>{1, 2, 3});
  TempFile file("safeqp_trace_selected");
  safeqp::TraceWriterOptions options;
  options.output = s.output;
  options.chunk_bytes = 200;  // several chunks and a partial last one
  const MemorySink m = RunBoth(s, file.path(), options);
  const H5File f(file.path());
  const std::vector<int> sel = {1, 2, 3};
  const std::size_t T = m.t.size();
  CHECK(ReadDoubles(f, "/rp/t") == m.t);
  CHECK(ReadDoubles(f, "/rp/p") == Select(m.p, T, 4, 2, sel));
  CHECK(ReadDoubles(f, "/rp/d") == Select(m.d, T, 4, 1, sel));
  CHECK(Read<std::int8_t>(f, "/rp/status", H5T_NATIVE_INT8) == Select(m.status, T, 4, 1, sel));
  CHECK(ReadDoubles(f, "/rp/z") == SelectStates(m, sel));
  CHECK(Shape(f, "/rp/p") == std::vector<hsize_t>{T, 3, 2});
  CHECK(Shape(f, "/rp/z") == std::vector<hsize_t>{T, 4});  // a2: 2, a3: 2, a4: 0 states
  for (const char* absent : {"v", "v_star", "v_c", "active", "min_distance"}) {
    CAPTURE(absent);
    CHECK_FALSE(f.Has(std::string("/rp/") + absent));
  }
  CHECK(StringsAttr(f, "/rp", "recorded_fields") ==
        std::vector<std::string>{"t", "p", "d", "status", "z"});
  CHECK(StringsAttr(f, "/rp", "agent_names") == std::vector<std::string>{"a2", "a3", "a4"});
  CHECK(IntsAttr(f, "/rp", "recorded_agents") == std::vector<std::int64_t>{1, 2, 3});
  CHECK(ReadDoubles(f, "/rp/t").size() == T);
  // Per-agent metrics still cover every agent.
  const hid_t a = H5Aopen_by_name(f.id, "/rp", "stall_time", H5P_DEFAULT, H5P_DEFAULT);
  const hid_t space = H5Aget_space(a);
  CHECK(H5Sget_simple_extent_npoints(space) == 4);
  H5Sclose(space);
  H5Aclose(a);
}

TEST_CASE("Agents without actuation states record no z", "[trace_output]") {
  const Scenario s = Load(kFourAgents + "output: {agents: [a1, a4]}\n");
  TempFile file("safeqp_trace_no_z");
  safeqp::TraceWriterOptions options;
  options.output = s.output;
  const MemorySink m = RunBoth(s, file.path(), options);
  const H5File f(file.path());
  CHECK_FALSE(f.Has("/rp/z"));
  CHECK(ReadDoubles(f, "/rp/v") == Select(m.v, m.t.size(), 4, 2, {0, 3}));
  CHECK(ReadDoubles(f, "/rp/min_distance") == m.min_distance);
  CHECK(StringsAttr(f, "/rp", "recorded_fields") ==
        std::vector<std::string>{"t", "p", "v", "v_star", "v_c", "d", "status", "active",
                                 "min_distance"});
}

// --- Sizes and the automatic decimation ----------------------------------------

TEST_CASE("TraceFrames counts the frames the simulator records", "[trace_output]") {
  Scenario s = Load(kFourAgents);
  const safeqp::SimWorld world = s.BuildWorld();
  auto filter = safeqp::SafetyFilter::Create(s.filters[0], 2);
  for (int k : {1, 2, 7, 123, 124, 500}) {
    CAPTURE(k);
    s.simulation.record_every = k;
    MemorySink mem;
    safeqp::Simulate(world, *filter, s.simulation, &mem);
    CHECK(mem.t.size() == safeqp::TraceFrames(s.simulation.Steps(), k));
  }
}

TEST_CASE(
    "By default, datasets of at least kTraceCompressMinBytes are compressed, smaller ones "
    "stored raw",
    "[trace_output]") {
  // 4 agents in 2-D for 700 s at 10 ms: p holds 70,001 frames x 64 bytes,
  // above 4 MiB; status 70,001 x 4 bytes, below.
  const Scenario s = Load(kFourAgents, {"simulation.duration=700", "output.fields=[p, status]"});
  TempFile file("safeqp_trace_auto");
  const MemorySink mem = RunBoth(s, file.path(), safeqp::TraceWriterOptions());
  const H5File f(file.path());
  REQUIRE(f.id >= 0);
  const hsize_t frames = mem.t.size();
  REQUIRE(frames * 4 * 2 * sizeof(double) >= safeqp::kTraceCompressMinBytes);
  REQUIRE(frames * 4 < safeqp::kTraceCompressMinBytes);
  const Storage p = StorageOf(f, "/rp/p");
  REQUIRE(p.filters.size() == 2);
  CHECK(p.filters[0] == H5Z_FILTER_SHUFFLE);
  CHECK(p.filters[1] == H5Z_FILTER_DEFLATE);
  CHECK(p.deflate_level == static_cast<unsigned>(safeqp::kTraceDeflateLevel));
  for (const char* name : {"/rp/status", "/rp/t"}) {
    CAPTURE(name);
    const Storage st = StorageOf(f, name);
    CHECK(st.chunked);
    CHECK(st.filters.empty());
  }
}

TEST_CASE("TraceFrameBytes adds the bytes of each recorded dataset", "[trace_output]") {
  const Scenario s = Load(kFourAgents);
  TraceShape shape = safeqp::RecordedShape(s);
  CHECK(shape.agents == 4);
  CHECK(shape.state == 4);
  // t 8, p v v_star v_c 4 x 4 x 2 x 8, d 4 x 8, status 4, active 4 x 16, z 4 x 8, min 8.
  CHECK(safeqp::TraceFrameBytes(shape) == 8 + 256 + 32 + 4 + 64 + 32 + 8);
  shape.fields = {};
  CHECK(safeqp::TraceFrameBytes(shape) == 8);
  // And it is what a file holds, uncompressed.
  TempFile file("safeqp_trace_bytes");
  safeqp::TraceWriterOptions raw;
  raw.deflate_level = 0;
  const MemorySink m = RunBoth(s, file.path(), raw);
  const H5File f(file.path());
  hsize_t stored = 0;
  for (const char* name :
       {"t", "p", "v", "v_star", "v_c", "d", "status", "active", "z", "min_distance"}) {
    const hid_t set = H5Dopen2(f.id, (std::string("/rp/") + name).c_str(), H5P_DEFAULT);
    stored += H5Dget_storage_size(set);
    H5Dclose(set);
  }
  CHECK(stored == safeqp::EstimateTraceBytes(safeqp::RecordedShape(s), s.simulation.Steps(), 1, 1));
}

TEST_CASE("DefaultRecordEvery is the smallest decimation within the budget", "[trace_output]") {
  std::mt19937_64 rng(9);
  auto uniform = [&](std::uint64_t lo, std::uint64_t hi) {
    return std::uniform_int_distribution<std::uint64_t>(lo, hi)(rng);
  };
  for (int trial = 0; trial < 300; ++trial) {
    TraceShape shape;
    shape.dim = static_cast<int>(uniform(2, 3));
    shape.agents = uniform(0, 3000);
    shape.state = uniform(0, 8) * shape.agents;
    for (bool& b : shape.fields) b = uniform(0, 1) == 1;
    const long steps = static_cast<long>(uniform(0, 3000));
    const int runs = static_cast<int>(uniform(1, 3));
    const std::uint64_t budget = uniform(16, std::uint64_t{1} << uniform(5, 30));
    CAPTURE(trial, shape.agents, shape.state, steps, runs, budget);
    // Brute force: the first K whose estimate fits.
    int expected = static_cast<int>(std::max(steps, 1L));
    for (int k = 1; k <= std::max(steps, 1L); ++k) {
      if (safeqp::EstimateTraceBytes(shape, steps, k, runs) <= budget) {
        expected = k;
        break;
      }
    }
    const int k = safeqp::DefaultRecordEvery(shape, steps, runs, budget);
    CHECK(k == expected);
    const bool fits = safeqp::EstimateTraceBytes(shape, steps, k, runs) <= budget;
    // Either it fits, or nothing fits and K gives the fewest frames.
    CHECK((fits || safeqp::TraceFrames(steps, k) == safeqp::TraceFrames(steps, 1 << 30)));
  }
}

TEST_CASE("The paper's scenarios keep record_every = 1", "[trace_output]") {
  int checked = 0;
  for (const auto& e : fs::directory_iterator(SourcePath("scenarios/paper"))) {
    if (e.path().extension() != ".yaml") continue;
    const LoadResult r = safeqp::LoadScenarioFile(e.path().string());
    CAPTURE(e.path().string());
    REQUIRE(r.ok());
    CHECK(safeqp::ResolveRecordEvery(r.scenario, static_cast<int>(r.scenario.filters.size())) == 1);
    ++checked;
  }
  CHECK(checked >= 4);
}

TEST_CASE("A 1000-agent 60 s trace at dt = 1 ms stays under 200 MB", "[trace_output]") {
  Scenario s;
  s.name = "circle1000";
  s.record_every_auto = true;
  s.simulation.dt = s.simulation.dt_control = 1e-3;
  s.simulation.duration = 60;
  s.filters.resize(2);  // rp and rprf, as tools/make_circle_scenario.py writes
  s.agents.resize(1000);
  for (safeqp::AgentSpec& a : s.agents) {
    a.actuation.type = safeqp::ActuationSpec::Type::kLinear;
    safeqp::CrazyflieModel(&a.actuation.A, &a.actuation.B, &a.actuation.C);
  }
  const int k = safeqp::ResolveRecordEvery(s, 2);
  CHECK(k == 138);  // the figure scenarios/README.md quotes
  const std::uint64_t bytes =
      safeqp::EstimateTraceBytes(safeqp::RecordedShape(s), s.simulation.Steps(), k, 2);
  CHECK(bytes <= safeqp::kTraceBudgetBytes);
  CHECK(bytes < 200'000'000);
  // An explicit decimation wins.
  s.record_every_auto = false;
  s.simulation.record_every = 1;
  CHECK(safeqp::ResolveRecordEvery(s, 2) == 1);
}

TEST_CASE("record_every is automatic only when the scenario does not give it", "[trace_output]") {
  CHECK(Load(kFourAgents).record_every_auto);
  const Scenario given = Load(kFourAgents, {"simulation.record_every=3"});
  CHECK_FALSE(given.record_every_auto);
  CHECK(given.simulation.record_every == 3);
  const std::string no_sim = kFourAgents.substr(0, kFourAgents.find("simulation:"));
  CHECK(Load(no_sim).record_every_auto);
  CHECK(Scenario().record_every_auto == false);  // scenarios built in code
}

// --- Run plan -------------------------------------------------------------------

TEST_CASE("A run plan refuses a trace beyond the free space, or memory beyond RAM",
          "[trace_output]") {
  safeqp::RunPlan p;
  p.runs = 2;
  p.agents = 1000;
  p.record_every = 1;
  p.frames = 60001;
  p.frame_bytes = 153016;
  p.trace_bytes = 2 * 60001 * 153016ull;
  p.directory = "/data";
  p.free_bytes = 10ull << 30;
  p.memory_bytes = 20ull << 20;
  p.physical_bytes = 8ull << 30;
  const std::string disk = safeqp::RunPlanProblem(p);
  CHECK_THAT(disk, Contains("17 GiB") && Contains("10 GiB") && Contains("/data") &&
                       Contains("60001 frames") && Contains("record_every") &&
                       Contains("output.fields") && Contains("output.agents"));
  p.free_bytes = 0;  // unknown: not checked
  CHECK(safeqp::RunPlanProblem(p).empty());
  p.free_bytes = p.trace_bytes;
  CHECK(safeqp::RunPlanProblem(p).empty());
  p.memory_bytes = 9ull << 30;
  const std::string memory = safeqp::RunPlanProblem(p);
  CHECK_THAT(memory, Contains("9.0 GiB") && Contains("8.0 GiB") && Contains("1000 agents"));
}

TEST_CASE("The memory estimate grows with agents, states and threads", "[trace_output]") {
  Scenario s = Load(kFourAgents);
  const std::uint64_t one = safeqp::EstimateRunMemory(s, 1);
  CHECK(safeqp::EstimateRunMemory(s, 4) > one);
  s.agents.push_back(s.agents[0]);
  CHECK(safeqp::EstimateRunMemory(s, 1) > one);
  const safeqp::RunPlan plan = safeqp::PlanRun(s, 1, "/tmp/x.h5", 1);
  CHECK(plan.directory == "/tmp");
  CHECK(plan.physical_bytes > 0);
  CHECK(plan.record_every == 1);
  CHECK(safeqp::RunPlanProblem(plan).empty());
}

// --- Bad input --------------------------------------------------------------------

std::string BadOutput(const std::string& name) {
  return SourcePath("tests/fixtures/bad_output/" + name + ".yaml");
}

/// Loads bad_output/<name>.yaml and checks its only error.
void CheckOnlyError(const std::string& name, const std::string& path, int line, int column,
                    const std::vector<std::string>& words) {
  const LoadResult r = safeqp::LoadScenarioFile(BadOutput(name));
  std::string all;
  for (const LoadMessage& m : r.errors) all += m.ToString() + "\n";
  INFO(all);
  REQUIRE(r.errors.size() == 1);
  const LoadMessage& e = r.errors[0];
  CHECK(e.file == BadOutput(name));
  CHECK(e.line == line);
  CHECK(e.column == column);
  CHECK(e.path == path);
  for (const std::string& w : words) CHECK_THAT(e.message, Contains(w));
  CHECK_FALSE(e.warning);
}

TEST_CASE("An unknown output field lists the valid ones and suggests the nearest",
          "[trace_output][loader]") {
  CheckOnlyError("unknown_field", "output.fields[1]", 19, 15,
                 {"unknown trace field 'v_str'", "did you mean 'v_star'?",
                  "p, v, v_star, v_c, d, status, active, z, min_distance", "t is always recorded"});
}

TEST_CASE("A field listed twice is an error naming the first entry", "[trace_output][loader]") {
  CheckOnlyError("duplicate_field", "output.fields[2]", 22, 7,
                 {"duplicate field 'p'", "output.fields[0]"});
}

TEST_CASE("An unknown agent name is an error with the nearest name", "[trace_output][loader]") {
  CheckOnlyError("unknown_agent", "output.agents[1]", 19, 16,
                 {"no agent named 'leeder'", "did you mean 'leader'?", "a1, a2, leader"});
}

TEST_CASE("An agent listed twice is an error naming the first entry", "[trace_output][loader]") {
  CheckOnlyError("duplicate_agent", "output.agents[2]", 19, 20,
                 {"duplicate agent 'a2'", "output.agents[0]"});
}

TEST_CASE("A name shared by two agents cannot select one", "[trace_output][loader]") {
  CheckOnlyError("ambiguous_agent", "output.agents[0]", 19, 12,
                 {"2 agents are named 'twin'", "agents[0], agents[1]", "unique names"});
}

TEST_CASE("An empty output.agents is an error (leave it out to record all)",
          "[trace_output][loader]") {
  CheckOnlyError("empty_agents", "output.agents", 19, 11,
                 {"at least one agent", "leave out output.agents"});
}

TEST_CASE("An unknown key under output suggests the right one", "[trace_output][loader]") {
  CheckOnlyError("unknown_key", "output.field", 19, 3,
                 {"unknown key 'field'", "did you mean 'fields'?", "allowed keys: fields, agents"});
}

TEST_CASE("output.fields must be a sequence", "[trace_output][loader]") {
  CheckOnlyError("fields_not_sequence", "output.fields", 19, 11,
                 {"expected a sequence of trace fields", "got a string 'p'"});
}

TEST_CASE("Every output key is read, t may be listed, agents keep scenario order",
          "[trace_output][loader]") {
  const Scenario s = Load(kFourAgents +
                          "output:\n  fields: [t, min_distance, v]\n"
                          "  agents: [a4, a1]\n");
  for (int k = 0; k < safeqp::kNumTraceFields; ++k) {
    const TraceField f = static_cast<TraceField>(k);
    CAPTURE(safeqp::ToString(f));
    CHECK(s.output.Records(f) == (f == TraceField::kMinDistance || f == TraceField::kV));
  }
  CHECK(s.output.agents == std::vector<int>{0, 3});
  const Scenario none = Load(kFourAgents + "output: {fields: []}\n");
  for (bool b : none.output.fields) CHECK_FALSE(b);
  const Scenario all = Load(kFourAgents);
  for (bool b : all.output.fields) CHECK(b);
  CHECK(all.output.agents.empty());
  for (int k = 0; k < safeqp::kNumTraceFields; ++k) {
    CHECK(std::string(safeqp::ToString(static_cast<TraceField>(k))) == kAllFields[k]);
  }
}

TEST_CASE("Scenario::Validate checks output.agents indices", "[trace_output]") {
  Scenario s = Load(kFourAgents);
  s.output.agents = {1, 4};
  safeqp::Problems p = s.Validate();
  REQUIRE(p.size() == 1);
  CHECK(p[0].path == "output.agents[1]");
  s.output.agents = {2, 2};
  p = s.Validate();
  REQUIRE(p.size() == 1);
  CHECK_THAT(p[0].message, Contains("ascending and unique"));
}

// --- The executable -----------------------------------------------------------------

TEST_CASE("run refuses a trace larger than the free disk space before simulating",
          "[trace_output][cli]") {
  Sandbox box;
  // 100 agents recording every step of 10^9 steps: ~9.5 TiB before compression.
  std::string text = "name: huge\nsafety: {D: 0.3, D_s: 0.4}\nagents:\n";
  for (int i = 0; i < 100; ++i) {
    text += "  - {position: [" + std::to_string(i) +
            ", 0], command: {type: constant, velocity: "
            "[0, 1]}}\n";
  }
  text += "filters: [{type: rp}]\nsimulation: {dt: 0.001, duration: 1000000, record_every: 1}\n";
  std::ofstream(box.work() / "huge.yaml") << text;
  const Result r = box.Run({"run", "huge.yaml", "-o", "huge.h5"});
  INFO(Show(r));
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("huge.yaml: the trace needs up to") && Contains("TiB") &&
                        Contains("1000000001 frames") && Contains("free") &&
                        Contains("output.fields"));
  CHECK(box.Files() == std::set<std::string>{"huge.yaml"});
}

TEST_CASE("run stores a scenario text beyond 64 KiB and the selection it recorded",
          "[trace_output][cli]") {
  Sandbox box;
  // A crowd's scenario text: here 100 KiB of comment.
  std::string text = "# " + std::string(100 * 1024, 'x') + "\n" + kFourAgents +
                     "output: {fields: [p], agents: [a2]}\n";
  std::ofstream(box.work() / "big.yaml") << text;
  const Result r = box.Run({"run", "big.yaml", "-o", "big.h5"});
  INFO(Show(r));
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, !Contains("note: recording"));  // K = 1: no note
  const H5File f((box.work() / "big.h5").string());
  REQUIRE(f.id >= 0);
  CHECK(StringsAttr(f, "/", "scenario") == std::vector<std::string>{text});
  CHECK(StringsAttr(f, "/rp", "recorded_fields") == std::vector<std::string>{"t", "p"});
  CHECK(IntsAttr(f, "/rp", "recorded_agents") == std::vector<std::int64_t>{1});
  CHECK(IntsAttr(f, "/rp", "record_every") == std::vector<std::int64_t>{1});
  CHECK(IntsAttr(f, "/rp", "record_every_auto") == std::vector<std::int64_t>{1});
  CHECK(Shape(f, "/rp/p") == std::vector<hsize_t>{124, 1, 2});
}

}  // namespace
