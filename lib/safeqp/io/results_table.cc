#include "safeqp/io/results_table.h"

#include <hdf5.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "safeqp/core/json.h"
#include "safeqp/core/version.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/units.h"
#include "safeqp/io/yaml_guard.h"

namespace safeqp {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class RecordVisitor final : public MetricVisitor {
 public:
  explicit RecordVisitor(RunRecord* r) : r_(r) {}
  void Scalar(const char* name, double value) override { r_->numbers.emplace_back(name, value); }
  void Integer(const char* name, long value) override {
    r_->numbers.emplace_back(name, static_cast<double>(value));
  }
  void Boolean(const char* name, bool value) override {
    r_->numbers.emplace_back(name, value ? 1.0 : 0.0);
  }
  void Text(const char* name, const std::string& value) override {
    const std::string n = name;
    if (n == "status") {
      StringToEnum(RunStatusNames(), value, &r_->status);
    } else if (n == "message") {
      r_->message = value;
    } else {
      r_->texts.emplace_back(n, value);
    }
  }
  void PerAgent(const char* name, const std::vector<double>& value) override {
    r_->arrays.emplace_back(name, value);
  }

 private:
  RunRecord* r_;
};

std::string StringList(const std::vector<std::string>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + JsonString(v[i]);
  return s + "]";
}

double ToDouble(const YAML::Node& n) {
  if (!n || n.IsNull() || !n.IsScalar()) return kNaN;
  const std::string& s = n.Scalar();
  if (s == "null") return kNaN;
  return std::strtod(s.c_str(), nullptr);
}

}  // namespace

void FillMetrics(const RunSummary& s, RunRecord* r) {
  RecordVisitor v(r);
  VisitMetrics(s, &v);
}

std::string HeaderLine(const SweepHeader& h) {
  return "{\"safeqp_sweep\":1,\"fingerprint\":" + JsonString(h.fingerprint) +
         ",\"shard\":" + JsonString(std::to_string(h.shard_k) + "/" + std::to_string(h.shard_n)) +
         ",\"runs\":" + std::to_string(h.runs_total) + ",\"filters\":" + StringList(h.filters) +
         ",\"parameters\":" + StringList(h.parameters) +
         ",\"sweep_text\":" + JsonString(h.sweep_text) +
         ",\"base_text\":" + JsonString(h.base_text) + "}";
}

std::string RecordLine(const RunRecord& r) {
  std::string s = "{\"run\":" + std::to_string(r.run) + ",\"point\":" + std::to_string(r.point) +
                  ",\"filter\":" + std::to_string(r.filter) +
                  ",\"seed\":" + std::to_string(r.seed) + ",\"params\":" + StringList(r.params) +
                  ",\"status\":" + JsonString(ToString(r.status)) +
                  ",\"message\":" + JsonString(r.message) + ",\"numbers\":{";
  for (size_t i = 0; i < r.numbers.size(); ++i) {
    s += (i ? "," : "") + JsonString(r.numbers[i].first) + ":" + JsonNumber(r.numbers[i].second);
  }
  s += "},\"texts\":{";
  for (size_t i = 0; i < r.texts.size(); ++i) {
    s += (i ? "," : "") + JsonString(r.texts[i].first) + ":" + JsonString(r.texts[i].second);
  }
  s += "},\"arrays\":{";
  for (size_t i = 0; i < r.arrays.size(); ++i) {
    s += (i ? "," : "") + JsonString(r.arrays[i].first) + ":[";
    for (size_t k = 0; k < r.arrays[i].second.size(); ++k) {
      s += (k ? "," : "") + JsonNumber(r.arrays[i].second[k]);
    }
    s += "]";
  }
  return s + "}}";
}

bool ParseJournal(const std::string& text, SweepHeader* h, std::vector<RunRecord>* records,
                  std::size_t* good_bytes, std::string* error) {
  records->clear();
  *good_bytes = 0;
  std::size_t pos = 0;
  bool have_header = false;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // A torn last line (no newline yet).
    const std::string line = text.substr(pos, nl - pos);
    // Through the guard: a damaged line must end the parse, never hang it.
    const YAML::Node n = ParseYaml(line).root;
    if (!n.IsMap()) break;
    try {
      if (!have_header) {
        if (!n["safeqp_sweep"]) {
          *error = "not a safeqp sweep journal (no header line)";
          return false;
        }
        h->fingerprint = n["fingerprint"].as<std::string>();
        const std::string shard = n["shard"].as<std::string>();
        std::sscanf(shard.c_str(), "%d/%d", &h->shard_k, &h->shard_n);
        h->runs_total = n["runs"].as<long>();
        h->filters = n["filters"].as<std::vector<std::string>>();
        h->parameters = n["parameters"].as<std::vector<std::string>>();
        h->sweep_text = n["sweep_text"].as<std::string>();
        h->base_text = n["base_text"].as<std::string>();
        have_header = true;
      } else {
        RunRecord r;
        r.run = n["run"].as<long>();
        r.point = n["point"].as<long>();
        r.filter = n["filter"].as<int>();
        r.seed = n["seed"].as<std::uint64_t>();
        r.params = n["params"].as<std::vector<std::string>>();
        // A status this version does not know ends the parse like a damaged line.
        if (!StringToEnum(RunStatusNames(), n["status"].as<std::string>(), &r.status)) break;
        r.message = n["message"].as<std::string>();
        // Named nodes: iterators and range-for over a temporary node (n["..."],
        // it->second) would outlive it.
        const YAML::Node numbers = n["numbers"], texts = n["texts"], arrays = n["arrays"];
        for (auto it = numbers.begin(); it != numbers.end(); ++it) {
          const YAML::Node key = it->first, value = it->second;
          r.numbers.emplace_back(key.as<std::string>(), ToDouble(value));
        }
        for (auto it = texts.begin(); it != texts.end(); ++it) {
          const YAML::Node key = it->first, value = it->second;
          r.texts.emplace_back(key.as<std::string>(), value.as<std::string>());
        }
        for (auto it = arrays.begin(); it != arrays.end(); ++it) {
          const YAML::Node key = it->first, values = it->second;
          std::vector<double> v;
          for (std::size_t k = 0; k < values.size(); ++k) v.push_back(ToDouble(values[k]));
          r.arrays.emplace_back(key.as<std::string>(), v);
        }
        records->push_back(std::move(r));
      }
    } catch (const YAML::Exception&) {
      break;
    }
    pos = nl + 1;
    *good_bytes = pos;
  }
  if (!have_header) {
    *error = "not a safeqp sweep journal (no header line)";
    return false;
  }
  return true;
}

namespace {

// Column layout of a set of records: names in first-seen order.
struct Columns {
  std::vector<std::string> numbers, texts, arrays;
  std::map<std::string, std::size_t> array_width;
};

Columns Layout(const std::vector<RunRecord>& records) {
  Columns c;
  auto add = [](std::vector<std::string>* v, const std::string& n) {
    if (std::find(v->begin(), v->end(), n) == v->end()) v->push_back(n);
  };
  for (const RunRecord& r : records) {
    for (const auto& x : r.numbers) add(&c.numbers, x.first);
    for (const auto& x : r.texts) add(&c.texts, x.first);
    for (const auto& x : r.arrays) {
      add(&c.arrays, x.first);
      c.array_width[x.first] = std::max(c.array_width[x.first], x.second.size());
    }
  }
  return c;
}

template <typename T>
const T* Lookup(const std::vector<std::pair<std::string, T>>& v, const std::string& name) {
  for (const auto& x : v) {
    if (x.first == name) return &x.second;
  }
  return nullptr;
}

// Attributes unit (and boolean = 1 for a 0/1 flag) of metric column `name`.
void WriteUnit(H5Writer* f, const std::string& name) {
  bool boolean = false;
  f->Attr("/results/" + name, "unit", MetricUnit(name, &boolean));
  if (boolean) f->Attr("/results/" + name, "boolean", std::int64_t{1});
}

bool IsNumber(const std::string& s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size();
}

}  // namespace

bool WriteResults(const std::string& path, const SweepHeader& h,
                  const std::vector<RunRecord>& records, bool complete, std::string* error) {
  H5Writer f(path);
  const std::uint64_t R = records.size();
  f.Attr("/", "safeqp_version", std::string(kVersion));
  f.Group("/results");
  std::vector<std::int32_t> run(R), point(R), filter(R);
  std::vector<double> seed(R);
  std::vector<std::string> status(R), message(R);
  for (std::size_t i = 0; i < R; ++i) {
    run[i] = static_cast<std::int32_t>(records[i].run);
    point[i] = static_cast<std::int32_t>(records[i].point);
    filter[i] = records[i].filter;
    seed[i] = static_cast<double>(records[i].seed);
    status[i] = ToString(records[i].status);
    message[i] = records[i].message;
  }
  f.Write("/results/run", {R}, run.data());
  f.Write("/results/point", {R}, point.data());
  f.Write("/results/filter", {R}, filter.data());
  f.Write("/results/seed", {R}, seed.data());
  f.Write("/results/status", status);
  f.Write("/results/message", message);
  f.Group("/results/param");
  for (std::size_t k = 0; k < h.parameters.size(); ++k) {
    std::vector<double> num(R);
    std::vector<std::string> text(R);
    bool numeric = true;
    for (std::size_t i = 0; i < R; ++i) {
      text[i] = k < records[i].params.size() ? records[i].params[k] : "";
      numeric = numeric && IsNumber(text[i], &num[i]);
    }
    const std::string name = "/results/param/" + std::to_string(k);
    if (numeric) {
      f.Write(name, {R}, num.data());
    } else {
      f.Write(name, text);
    }
    f.Attr(name, "path", h.parameters[k]);
    f.Attr(name, "unit", FieldUnit(h.parameters[k]));
  }
  const Columns c = Layout(records);
  for (const std::string& n : c.numbers) {
    std::vector<double> col(R, kNaN);
    for (std::size_t i = 0; i < R; ++i) {
      if (const double* v = Lookup(records[i].numbers, n)) col[i] = *v;
    }
    f.Write("/results/" + n, {R}, col.data());
    WriteUnit(&f, n);
  }
  for (const std::string& n : c.texts) {
    std::vector<std::string> col(R);
    for (std::size_t i = 0; i < R; ++i) {
      if (const std::string* v = Lookup(records[i].texts, n)) col[i] = *v;
    }
    f.Write("/results/" + n, col);
  }
  for (const std::string& n : c.arrays) {
    const std::size_t W = c.array_width.at(n);
    std::vector<double> col(R * W, kNaN);
    for (std::size_t i = 0; i < R; ++i) {
      if (const std::vector<double>* v = Lookup(records[i].arrays, n)) {
        std::copy(v->begin(), v->end(), col.begin() + i * W);
      }
    }
    f.Write("/results/" + n, {R, static_cast<std::uint64_t>(W)}, col.data());
    WriteUnit(&f, n);
  }
  f.Attr("/results", "parameter_paths", h.parameters);
  f.Attr("/results", "filter_names", h.filters);
  f.Attr("/results", "fingerprint", h.fingerprint);
  f.Attr("/results", "shard", std::to_string(h.shard_k) + "/" + std::to_string(h.shard_n));
  f.Attr("/results", "runs_total", static_cast<std::int64_t>(h.runs_total));
  f.Attr("/results", "complete", static_cast<std::int64_t>(complete ? 1 : 0));
  std::string journal = HeaderLine(h) + "\n";
  for (const RunRecord& r : records) journal += RecordLine(r) + "\n";
  f.Write("/journal", {journal.size()}, reinterpret_cast<const std::uint8_t*>(journal.data()));
  if (!f.Commit()) {
    *error = f.error();
    return false;
  }
  return true;
}

bool ReadResultsJournal(const std::string& path, std::string* journal, bool* complete,
                        std::string* error) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) {
    *error = path + ": not an HDF5 file safeqp can read";
    return false;
  }
  bool ok = false;
  const hid_t set = H5Dopen2(file, "/journal", H5P_DEFAULT);
  if (set >= 0) {
    const hid_t space = H5Dget_space(set);
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    journal->assign(static_cast<std::size_t>(std::max<hssize_t>(n, 0)), '\0');
    ok = n >= 0 &&
         H5Dread(set, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, journal->data()) >= 0;
    H5Sclose(space);
    H5Dclose(set);
  }
  *complete = false;
  const hid_t attr = H5Aopen_by_name(file, "/results", "complete", H5P_DEFAULT, H5P_DEFAULT);
  if (attr >= 0) {
    std::int64_t v = 0;
    if (H5Aread(attr, H5T_NATIVE_INT64, &v) >= 0) *complete = v == 1;
    H5Aclose(attr);
  }
  H5Fclose(file);
  if (!ok) *error = path + ": not a safeqp sweep results file (no /journal)";
  return ok;
}

bool WriteCsv(const std::string& path, const SweepHeader& h, const std::vector<RunRecord>& records,
              std::string* error) {
  const std::string tmp = path + ".tmp";
  std::ofstream out(tmp);
  if (!out) {
    *error = path + ": cannot write";
    return false;
  }
  const Columns c = Layout(records);
  auto quote = [](const std::string& s) {
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  out << "run,point,filter,seed";
  for (const std::string& p : h.parameters) out << "," << quote(p);
  out << ",status,message";
  for (const std::string& n : c.numbers) out << "," << n;
  for (const std::string& n : c.texts) out << "," << n;
  for (const std::string& n : c.arrays) {
    for (std::size_t k = 0; k < c.array_width.at(n); ++k) out << "," << n << "[" << k << "]";
  }
  out << "\n";
  for (const RunRecord& r : records) {
    out << r.run << "," << r.point << ","
        << (r.filter < static_cast<int>(h.filters.size()) ? h.filters[r.filter] : "?") << ","
        << r.seed;
    for (std::size_t k = 0; k < h.parameters.size(); ++k) {
      out << "," << quote(k < r.params.size() ? r.params[k] : "");
    }
    out << "," << ToString(r.status) << "," << quote(r.message);
    for (const std::string& n : c.numbers) {
      const double* v = Lookup(r.numbers, n);
      out << "," << (v ? JsonNumber(*v) : "");
    }
    for (const std::string& n : c.texts) {
      const std::string* v = Lookup(r.texts, n);
      out << "," << quote(v ? *v : "");
    }
    for (const std::string& n : c.arrays) {
      const std::vector<double>* v = Lookup(r.arrays, n);
      for (std::size_t k = 0; k < c.array_width.at(n); ++k) {
        out << "," << (v && k < v->size() ? JsonNumber((*v)[k]) : "");
      }
    }
    out << "\n";
  }
  out.close();
  if (!out || std::rename(tmp.c_str(), path.c_str()) != 0) {
    *error = path + ": cannot write (" + std::strerror(errno) + ")";
    std::remove(tmp.c_str());  // The previous CSV, if any, stays.
    return false;
  }
  return true;
}

}  // namespace safeqp
