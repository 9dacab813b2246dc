#include "safeqp/ident/log_table.h"

#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "safeqp/core/scenario.h"

namespace safeqp::ident {

const EnumNames<Delimiter>& DelimiterNames() {
  static const EnumNames<Delimiter> names = {{"auto", Delimiter::kAuto},
                                             {"whitespace", Delimiter::kWhitespace},
                                             {"comma", Delimiter::kComma},
                                             {"semicolon", Delimiter::kSemicolon},
                                             {"tab", Delimiter::kTab}};
  return names;
}

const char* ToString(Delimiter d) { return EnumToString(DelimiterNames(), d); }

namespace {

/// The per-agent datasets of a trace that become columns (io/trace_writer.h).
constexpr TraceField kReadFields[] = {TraceField::kP,  TraceField::kV, TraceField::kVStar,
                                      TraceField::kVC, TraceField::kD, TraceField::kStatus};

constexpr std::size_t kMaxFields = 10000;

std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> out;
  if (sep == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
      out.push_back(line.substr(i, j - i));
      i = j;
    }
    return out;
  }
  std::string field;
  for (const char c : line) {
    if (c == sep) {
      out.push_back(field);
      field.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  out.push_back(field);
  for (std::string& f : out) {  // trim
    const auto b = f.find_first_not_of(" \t"), e = f.find_last_not_of(" \t");
    f = b == std::string::npos ? "" : f.substr(b, e - b + 1);
  }
  return out;
}

std::string Available(const std::vector<std::string>& names) {
  std::string s;
  const std::size_t shown = std::min<std::size_t>(names.size(), 40);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + names[i];
  if (shown < names.size()) s += ", ... (" + std::to_string(names.size()) + " columns)";
  return s;
}

// Parses a field; NaN for empty / "nan" / "NaN" (any case), false when not a number.
bool ParseField(const std::string& s, double* out) {
  if (s.empty()) {
    *out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  std::string lower = s;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (lower == "nan" || lower == "-nan" || lower == "na") {
    *out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  const char* b = s.c_str();
  char* e = nullptr;
  errno = 0;
  const double d = std::strtod(b, &e);
  if (e == b || *e != '\0') return false;
  if (!std::isfinite(d)) return false;  // inf, or out of range
  *out = d;
  return true;
}

bool SelectColumns(const std::vector<std::string>& names, const std::vector<std::string>& wanted,
                   LogTable* out, std::vector<LoadMessage>* errors, int header_line) {
  out->all_columns = names;
  out->columns.clear();
  out->source_column.clear();
  bool ok = true;
  for (const std::string& w : wanted) {
    if (std::find(out->columns.begin(), out->columns.end(), w) != out->columns.end()) continue;
    const auto it = std::find(names.begin(), names.end(), w);
    if (it == names.end()) {
      errors->push_back({out->file, header_line, 0, "",
                         "no column named '" + w + "'; the columns are: " + Available(names)});
      ok = false;
      continue;
    }
    out->columns.push_back(w);
    out->source_column.push_back(static_cast<int>(it - names.begin()) + 1);
  }
  return ok;
}

}  // namespace

LoadMessage LogTable::Where(int row, int col, const std::string& message, bool warning) const {
  LoadMessage m;
  m.file = file;
  m.warning = warning;
  m.message = message;
  if (hdf5) {
    m.path = (col >= 0 ? columns[col] : std::string("row")) + " at time index " +
             std::to_string(line[row]);
  } else {
    m.line = line[row];
    if (col >= 0) {
      m.column = source_column[col];
      m.path = "column " + std::to_string(source_column[col]) + " '" + columns[col] + "'";
    }
  }
  return m;
}

bool ReadTextTable(const std::string& path, Delimiter delimiter,
                   const std::vector<std::string>& wanted, LogTable* out,
                   std::vector<LoadMessage>* errors, const std::vector<std::string>& columns) {
  const bool headerless = !columns.empty();
  *out = LogTable();
  out->file = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    errors->push_back(
        {path, 0, 0, "", "cannot open data file (" + std::string(std::strerror(errno)) + ")"});
    return false;
  }
  std::string line;
  int lineno = 0, header_line = 0;
  std::vector<std::string> names;
  char sep = ' ';
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find('\0') != std::string::npos) {
      errors->push_back({path, lineno, 0, "", "not a text file (NUL byte found)"});
      return false;
    }
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    if (header_line == 0) {
      header_line = lineno;
      switch (delimiter) {
        case Delimiter::kAuto:
          sep = line.find(',') != std::string::npos   ? ','
                : line.find(';') != std::string::npos ? ';'
                                                      : ' ';
          break;
        case Delimiter::kWhitespace:
          sep = ' ';
          break;
        case Delimiter::kComma:
          sep = ',';
          break;
        case Delimiter::kSemicolon:
          sep = ';';
          break;
        case Delimiter::kTab:
          sep = '\t';
          break;
      }
      names = headerless ? columns : Split(line, sep);
      if (headerless) {
        // No header: this is the first data row; its fields must match data.columns.
        if (!SelectColumns(names, wanted, out, errors, 0)) return false;
      }
      if (names.size() > kMaxFields) {
        errors->push_back({path, lineno, 0, "", "header has more than 10000 fields"});
        return false;
      }
      for (std::size_t i = 0; i < names.size(); ++i) {
        double d;
        if (names[i].empty()) {
          errors->push_back(
              {path, lineno, 0, "", "header field " + std::to_string(i + 1) + " is empty"});
          return false;
        }
        if (!headerless && i == 0 && ParseField(names[i], &d) && !std::isnan(d)) {
          errors->push_back({path, lineno, 1, "",
                             "the first row must be a header of column names, found the number '" +
                                 names[i] + "'"});
          return false;
        }
      }
      if (!headerless) {
        if (!SelectColumns(names, wanted, out, errors, header_line)) return false;
        continue;
      }
    }
    const std::vector<std::string> fields = Split(line, sep);
    if (fields.size() != names.size()) {
      errors->push_back({path, lineno, 0, "",
                         "row has " + std::to_string(fields.size()) + " fields but " +
                             (headerless ? "data.columns names " : "the header has ") +
                             std::to_string(names.size())});
      if (errors->size() >= 20) return false;
      continue;
    }
    out->line.push_back(lineno);
    for (std::size_t c = 0; c < out->columns.size(); ++c) {
      const std::string& f = fields[out->source_column[c] - 1];
      double d = 0.0;
      if (!ParseField(f, &d)) {
        errors->push_back(
            {path, lineno, out->source_column[c],
             "column " + std::to_string(out->source_column[c]) + " '" + out->columns[c] + "'",
             "not a number: '" + (f.size() > 40 ? f.substr(0, 40) + "..." : f) + "'"});
        if (errors->size() >= 20) return false;
      }
      out->values.push_back(d);
    }
  }
  if (header_line == 0) {
    errors->push_back(
        {path, 0, 0, "",
         headerless ? "the file is empty (no data row)" : "the file is empty (no header row)"});
    return false;
  }
  if (out->line.empty() && errors->empty()) {
    errors->push_back({path, header_line, 0, "", "the file has a header but no data rows"});
  }
  return errors->empty();
}

namespace {

// RAII HDF5 handle.
struct H5Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  H5Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~H5Handle() {
    if (id >= 0 && close) close(id);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
};

bool ReadDataset(hid_t file, const std::string& path, std::vector<hsize_t>* dims,
                 std::vector<double>* data) {
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) return false;
  H5Handle ds(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds.id < 0) return false;
  H5Handle space(H5Dget_space(ds.id), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id);
  if (rank < 1 || rank > 3) return false;
  dims->assign(rank, 0);
  H5Sget_simple_extent_dims(space.id, dims->data(), nullptr);
  hsize_t n = 1;
  for (hsize_t d : *dims) n *= d;
  data->assign(n, 0.0);
  if (n == 0) return true;
  return H5Dread(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data->data()) >= 0;
}

}  // namespace

bool ReadTraceTable(const std::string& path, const std::string& run,
                    const std::vector<std::string>& wanted, LogTable* out,
                    std::vector<LoadMessage>* errors) {
  *out = LogTable();
  out->file = path;
  out->hdf5 = true;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    errors->push_back({path, 0, 0, "", "not an HDF5 file (or cannot be opened)"});
    return false;
  }
  H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (file.id < 0) {
    errors->push_back({path, 0, 0, "", "cannot open HDF5 file"});
    return false;
  }
  // Run groups: every top-level group holding a dataset "t".
  std::vector<std::string> runs;
  H5G_info_t info;
  if (H5Gget_info(file.id, &info) >= 0) {
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      char name[256];
      if (H5Lget_name_by_idx(file.id, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                             H5P_DEFAULT) < 0) {
        continue;
      }
      const std::string t = std::string("/") + name + "/t";
      if (H5Lexists(file.id, (std::string("/") + name).c_str(), H5P_DEFAULT) > 0 &&
          H5Lexists(file.id, t.c_str(), H5P_DEFAULT) > 0) {
        runs.push_back(name);
      }
    }
  }
  std::string group = run;
  if (group.empty()) {
    if (runs.size() != 1) {
      errors->push_back({path, 0, 0, "data.run",
                         runs.empty() ? "no run group with a dataset 't' in the trace"
                                      : "the trace has several runs (" + Available(runs) +
                                            "); choose one with data.run"});
      return false;
    }
    group = runs[0];
  } else if (std::find(runs.begin(), runs.end(), group) == runs.end()) {
    errors->push_back(
        {path, 0, 0, "data.run", "no run '" + group + "' in the trace; runs: " + Available(runs)});
    return false;
  }
  std::vector<hsize_t> tdims;
  std::vector<double> t;
  if (!ReadDataset(file.id, "/" + group + "/t", &tdims, &t) || tdims.size() != 1) {
    errors->push_back({path, 0, 0, "", "/" + group + "/t: missing or not one-dimensional"});
    return false;
  }
  const hsize_t T = tdims[0];
  // Columns from the per-agent datasets.
  struct Source {
    std::vector<double> data;
    hsize_t agents = 0, inner = 1;
  };
  std::map<std::string, std::pair<std::string, int>> column_source;  // column -> (dataset, axis)
  std::map<std::string, Source> datasets;
  hsize_t agents = 0;
  const char* axes[] = {"x", "y", "z"};
  for (const TraceField f : kReadFields) {
    const char* name = ToString(f);
    std::vector<hsize_t> dims;
    Source s;
    if (!ReadDataset(file.id, "/" + group + "/" + name, &dims, &s.data)) continue;
    if (dims[0] != T || dims.size() < 2) continue;
    s.agents = dims[1];
    s.inner = dims.size() == 3 ? dims[2] : 1;
    agents = std::max(agents, s.agents);
    if (dims.size() == 3) {
      for (hsize_t a = 0; a < s.inner && a < 3; ++a) {
        column_source[std::string(name) + "_" + axes[a]] = {name, static_cast<int>(a)};
      }
    } else {
      column_source[name] = {name, -1};
    }
    datasets[name] = std::move(s);
  }
  // The agent column is the scenario's agent index: a trace recorded with
  // output.agents lists its agents' indices in the attribute recorded_agents.
  std::vector<std::int64_t> agent_index(agents);
  for (hsize_t a = 0; a < agents; ++a) agent_index[a] = static_cast<std::int64_t>(a);
  const std::string gpath = "/" + group;
  if (H5Aexists_by_name(file.id, gpath.c_str(), "recorded_agents", H5P_DEFAULT) > 0) {
    H5Handle attr(
        H5Aopen_by_name(file.id, gpath.c_str(), "recorded_agents", H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose);
    H5Handle space(H5Aget_space(attr.id), H5Sclose);
    if (attr.id >= 0 && H5Sget_simple_extent_npoints(space.id) == static_cast<hssize_t>(agents)) {
      std::vector<std::int64_t> recorded(agents);
      if (agents == 0 || H5Aread(attr.id, H5T_NATIVE_INT64, recorded.data()) >= 0)
        agent_index = recorded;
    }
  }
  std::vector<std::string> names = {"t", "agent"};
  for (const TraceField f : kReadFields) {
    const char* name = ToString(f);
    for (const auto& [col, src] : column_source) {
      if (src.first == name) names.push_back(col);
    }
  }
  if (!SelectColumns(names, wanted, out, errors, 0)) return false;
  for (hsize_t k = 0; k < T; ++k) {
    for (hsize_t a = 0; a < agents; ++a) {
      out->line.push_back(static_cast<int>(k));
      for (const std::string& col : out->columns) {
        double v = std::numeric_limits<double>::quiet_NaN();
        if (col == "t") {
          v = t[k];
        } else if (col == "agent") {
          v = static_cast<double>(agent_index[a]);
        } else {
          const auto& [ds, axis] = column_source.at(col);
          const Source& s = datasets.at(ds);
          if (a < s.agents) v = s.data[(k * s.agents + a) * s.inner + std::max(axis, 0)];
        }
        out->values.push_back(v);
      }
    }
  }
  for (int c = 0; c < static_cast<int>(out->columns.size()); ++c) out->source_column[c] = c + 1;
  return true;
}

}  // namespace safeqp::ident
