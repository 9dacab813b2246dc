#include "safeqp/ident/dataset.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace safeqp::ident {

namespace {

bool Eval(const RowFilter::Cond& c, double x) {
  using Op = RowFilter::Cond::Op;
  switch (c.op) {
    case Op::kEq:
      return x == c.value;
    case Op::kNe:
      return x != c.value;
    case Op::kLt:
      return x < c.value;
    case Op::kLe:
      return x <= c.value;
    case Op::kGt:
      return x > c.value;
    case Op::kGe:
      return x >= c.value;
  }
  return false;
}

int ColumnIndex(const LogTable& t, const std::string& name) {
  const auto it = std::find(t.columns.begin(), t.columns.end(), name);
  return it == t.columns.end() ? -1 : static_cast<int>(it - t.columns.begin());
}

bool Passes(const RowFilter& f, const LogTable& t, int row) {
  if (f.empty()) return true;
  for (const auto& conj : f.any_of) {
    bool all = true;
    for (const RowFilter::Cond& c : conj) {
      all = all && Eval(c, t.at(row, ColumnIndex(t, c.column)));
    }
    if (all) return true;
  }
  return false;
}

std::string Num(double v) { return FormatNumber(v, 10); }

void Append(std::vector<std::string>* v, const std::vector<std::string>& more) {
  for (const std::string& s : more) {
    if (!s.empty() && std::find(v->begin(), v->end(), s) == v->end()) v->push_back(s);
  }
}

// Per segment, subtract the mean or the least-squares line in time from every
// input and output column (data.detrend).
void Detrend(const IdentConfig& config, const std::string& file, Dataset* out,
             std::vector<LoadMessage>* errors) {
  const DataConfig& d = config.data;
  if (d.detrend == DataConfig::Detrend::kNone) return;
  for (Segment& s : out->segments) {
    const int T = s.samples();
    if (T <= config.model.order_max) {
      errors->push_back({config.config_file, d.detrend_line, d.detrend_column, "data.detrend",
                         "the segment of " + file + " lines " + std::to_string(s.first_line) + "-" +
                             std::to_string(s.last_line) + " has " + std::to_string(T) +
                             " samples, not more than the model order " +
                             std::to_string(config.model.order_max) +
                             ": detrending it would leave too little to fit (raise "
                             "data.min_segment_samples or use detrend: none)"});
      continue;
    }
    Eigen::MatrixXd X(T, d.detrend == DataConfig::Detrend::kLinear ? 2 : 1);
    X.col(0).setOnes();
    if (X.cols() == 2) X.col(1) = s.t.array() - s.t.mean();
    const auto qr = X.colPivHouseholderQr();
    s.u -= X * qr.solve(s.u);
    s.y -= X * qr.solve(s.y);
  }
}

}  // namespace

int Dataset::Samples(bool validation) const {
  int n = 0;
  for (const Segment& s : segments) n += s.validation == validation ? s.samples() : 0;
  return n;
}

int Dataset::Segments(bool validation) const {
  int n = 0;
  for (const Segment& s : segments) n += s.validation == validation ? 1 : 0;
  return n;
}

std::string Dataset::RecordName(int record) const {
  if (!record_names.empty()) return record_names[record];
  if (record_column.empty()) return "all";
  return record_column + " = " + Num(record_keys[record]);
}

Dataset DelayedInputs(const Dataset& data, const std::vector<int>& delay) {
  Dataset out = data;
  for (Segment& s : out.segments) {
    const Eigen::MatrixXd u = s.u;
    for (int a = 0; a < data.m; ++a) {
      for (int k = 0; k < s.samples(); ++k) s.u(k, a) = u(std::max(k - delay[a], 0), a);
    }
  }
  return out;
}

std::vector<std::string> NeededColumns(const IdentConfig& config) {
  const DataConfig& d = config.data;
  std::vector<std::string> cols;
  Append(&cols, {d.time});
  Append(&cols, d.inputs);
  Append(&cols, d.outputs);
  Append(&cols, {d.record});
  Append(&cols, d.filter.Columns());
  Append(&cols, config.split.estimation.Columns());
  Append(&cols, config.split.validation.Columns());
  return cols;
}

bool LoadDataset(const IdentConfig& config, Dataset* out, std::vector<LoadMessage>* errors,
                 std::vector<LoadMessage>* warnings) {
  const std::vector<std::string> cols = NeededColumns(config);
  const std::vector<std::string> files =
      config.data.files.empty() ? std::vector<std::string>{config.data.file} : config.data.files;
  auto read = [&](const std::string& file, LogTable* table) {
    return config.data.format == DataConfig::Format::kHdf5
               ? ReadTraceTable(file, config.data.run, cols, table, errors)
               : ReadTextTable(file, config.data.delimiter, cols, table, errors,
                               config.data.columns);
  };
  LogTable table;
  if (files.size() == 1) {
    if (!read(files[0], &table)) return false;
    return BuildDataset(config, table, out, errors, warnings);
  }
  // Several files: each is cut on its own (its records, gaps and median step),
  // then the segments are pooled and checked together.
  *out = Dataset();
  LogTable first;
  std::vector<double> steps;
  for (size_t f = 0; f < files.size(); ++f) {
    Dataset part;
    if (!read(files[f], &table)) return false;
    if (!BuildDataset(config, table, &part, errors, warnings, false)) return false;
    const std::string name = files[f].substr(files[f].rfind('/') + 1);
    if (f == 0) {
      first = table;
      *out = part;
      out->segments.clear();
      out->record_keys.clear();
      out->file = files[0];
    } else {
      out->file += ", " + files[f];
    }
    const int offset = static_cast<int>(out->record_keys.size());
    for (size_t k = 0; k < part.record_keys.size(); ++k) {
      out->record_keys.push_back(part.record_keys[k]);
      out->record_names.push_back(
          name + (part.record_column.empty() ? "" : ": " + part.RecordName(static_cast<int>(k))));
    }
    for (Segment& s : part.segments) {
      s.record += offset;
      for (int k = 0; k + 1 < s.samples(); ++k) steps.push_back(s.t[k + 1] - s.t[k]);
      out->segments.push_back(std::move(s));
    }
  }
  if (!steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    out->median_step = steps[steps.size() / 2];
  }
  const std::size_t errors_before = errors->size();
  CheckDataset(config, first, out, errors, warnings);
  return errors->size() == errors_before;
}

void CheckDataset(const IdentConfig& config, const LogTable& table, Dataset* out,
                  std::vector<LoadMessage>* errors, std::vector<LoadMessage>* warnings) {
  const DataConfig& d = config.data;
  const SplitConfig& split = config.split;
  const int m = out->m, p = out->p;
  std::vector<int> c_in;
  for (const std::string& s : d.inputs) c_in.push_back(ColumnIndex(table, s));
  if (out->Segments(false) == 0) {
    std::string what = "no estimation data: no segment of at least " +
                       std::to_string(d.min_segment_samples) + " samples";
    if (!d.filter.empty()) what += " passes data.filter (" + d.filter.text + ")";
    if (split.by == SplitConfig::By::kFilter)
      what += " and split.estimation (" + split.estimation.text + ")";
    errors->push_back({table.file, 0, 0, "", what});
    return;
  }
  if (split.by != SplitConfig::By::kNone && out->Segments(true) == 0) {
    warnings->push_back({table.file, 0, 0, "",
                         "no validation data: the split selects no validation segment", true});
  }
  // Excitation: every input must vary over the estimation data.
  for (int a = 0; a < m; ++a) {
    double lo = INFINITY, hi = -INFINITY;
    for (const Segment& s : out->segments) {
      if (s.validation) continue;
      lo = std::min(lo, s.u.col(a).minCoeff());
      hi = std::max(hi, s.u.col(a).maxCoeff());
    }
    if (!(hi - lo > 1e-12 * std::max(1.0, std::max(std::fabs(lo), std::fabs(hi))))) {
      LoadMessage e{table.file, 0, c_in[a] >= 0 ? table.source_column[c_in[a]] : 0,
                    "column '" + d.inputs[a] + "'",
                    "input is constant (" + Num(lo) +
                        ") over the estimation data: it does not excite the "
                        "system, so its dynamics cannot be identified"};
      errors->push_back(e);
    }
  }
  for (int a = 0; a < p; ++a) {
    double lo = INFINITY, hi = -INFINITY;
    for (const Segment& s : out->segments) {
      if (s.validation) continue;
      lo = std::min(lo, s.y.col(a).minCoeff());
      hi = std::max(hi, s.y.col(a).maxCoeff());
    }
    if (!(hi > lo)) {
      warnings->push_back({table.file, 0, 0, "column '" + d.outputs[a] + "'",
                           "output is constant over the estimation data: its fit % is undefined",
                           true});
    }
  }
}

bool BuildDataset(const IdentConfig& config, const LogTable& table, Dataset* out,
                  std::vector<LoadMessage>* errors, std::vector<LoadMessage>* warnings,
                  bool final_checks) {
  const DataConfig& d = config.data;
  const SplitConfig& split = config.split;
  *out = Dataset();
  out->file = table.file;
  out->m = static_cast<int>(d.inputs.size());
  out->p = static_cast<int>(d.outputs.size());
  out->position = d.output_kind == DataConfig::OutputKind::kPosition;
  out->input_names = d.inputs;
  out->output_names = d.outputs;
  out->record_column = d.record;
  const int m = out->m, p = out->p;
  const int c_time = d.time.empty() ? -1 : ColumnIndex(table, d.time);
  const int c_record = d.record.empty() ? -1 : ColumnIndex(table, d.record);
  std::vector<int> c_in, c_out;
  for (const std::string& s : d.inputs) c_in.push_back(ColumnIndex(table, s));
  for (const std::string& s : d.outputs) c_out.push_back(ColumnIndex(table, s));
  const std::size_t errors_before = errors->size();

  // Per record: its rows in order, with time and set (0 estimation, 1 validation, -1 cut).
  struct Row {
    int row;
    double t;
    int set;
  };
  std::map<double, int> record_of_key;
  std::vector<std::vector<Row>> records;
  std::vector<int> rows_seen;  // all rows of the record (for rate-based time)
  int nan_rows = 0, overlap = 0, first_overlap = -1;
  LoadMessage first_nan;
  for (int r = 0; r < table.rows(); ++r) {
    const double key = c_record >= 0 ? table.at(r, c_record) : 0.0;
    // A NaN anywhere in a used column: the row is unusable.
    int nan_col = -1;
    for (int c = 0; c < static_cast<int>(table.columns.size()); ++c) {
      if (std::isnan(table.at(r, c))) {
        nan_col = c;
        break;
      }
    }
    if (nan_col >= 0 && nan_col == c_record) {
      errors->push_back(table.Where(r, nan_col, "the record column is empty or NaN"));
      continue;
    }
    auto it = record_of_key.find(key);
    if (it == record_of_key.end()) {
      it = record_of_key.emplace(key, static_cast<int>(records.size())).first;
      records.emplace_back();
      rows_seen.push_back(0);
      out->record_keys.push_back(key);
    }
    const int rec = it->second;
    const int index_in_record = rows_seen[rec]++;
    if (nan_col >= 0) {
      if (d.on_nan == DataConfig::OnNan::kError) {
        errors->push_back(table.Where(r, nan_col, "empty or NaN value (data.on_nan: error)"));
        if (errors->size() - errors_before >= 20) return false;
        continue;
      }
      if (nan_rows++ == 0) first_nan = table.Where(r, nan_col, "");
      records[rec].push_back({r, std::numeric_limits<double>::quiet_NaN(), -1});
      continue;
    }
    const double t = c_time >= 0 ? table.at(r, c_time) : index_in_record / d.rate;
    int set = Passes(d.filter, table, r) ? 0 : -1;
    if (set == 0) {
      switch (split.by) {
        case SplitConfig::By::kNone:
        case SplitConfig::By::kTime:
          break;
        case SplitConfig::By::kRecord:
          set = std::find(split.validation_records.begin(), split.validation_records.end(), key) !=
                        split.validation_records.end()
                    ? 1
                    : 0;
          break;
        case SplitConfig::By::kFilter: {
          const bool e = Passes(split.estimation, table, r), v = Passes(split.validation, table, r);
          if (e && v && overlap++ == 0) first_overlap = r;
          set = e ? 0 : v ? 1 : -1;
          break;
        }
      }
    }
    records[rec].push_back({r, t, set});
  }
  if (overlap > 0) {
    errors->push_back(
        table.Where(first_overlap, -1,
                    std::to_string(overlap) + " row(s) match both split.estimation (" +
                        split.estimation.text + ") and split.validation (" + split.validation.text +
                        "), the first here; the two sets must not overlap"));
  }
  if (nan_rows > 0) {
    LoadMessage w = first_nan;
    w.warning = true;
    w.message = std::to_string(nan_rows) +
                " row(s) with an empty or NaN value in a used column were dropped "
                "(first here); each cuts its segment (data.on_nan: error makes this an error)";
    warnings->push_back(w);
  }
  if (errors->size() > errors_before) return false;

  // Time strictly increasing within each record (over its usable rows).
  for (const auto& rows : records) {
    const Row* prev = nullptr;
    for (const Row& row : rows) {
      if (std::isnan(row.t)) continue;
      if (prev && !(row.t > prev->t)) {
        std::string hint;
        if (d.record.empty())
          hint = "; if several records are interleaved, name their column in data.record";
        errors->push_back(table.Where(row.row, c_time,
                                      "time is not increasing: " + Num(row.t) + " s after " +
                                          Num(prev->t) + " s (line " +
                                          std::to_string(table.line[prev->row]) + ")" + hint));
        break;
      }
      prev = &row;
    }
  }
  if (errors->size() > errors_before) return false;

  // by: time: the first fraction of each record's kept duration is estimation.
  if (split.by == SplitConfig::By::kTime) {
    for (auto& rows : records) {
      double t0 = INFINITY, t1 = -INFINITY;
      for (const Row& row : rows) {
        if (row.set >= 0) t0 = std::min(t0, row.t), t1 = std::max(t1, row.t);
      }
      const double cut = t0 + split.estimation_fraction * (t1 - t0);
      for (Row& row : rows) {
        if (row.set >= 0) row.set = row.t < cut ? 0 : 1;
      }
    }
  }

  // Median step over consecutive kept rows; longer steps than max_gap_factor x
  // the median are gaps that cut segments.
  {
    std::vector<double> all;
    for (const auto& rows : records) {
      for (std::size_t i = 1; i < rows.size(); ++i) {
        if (rows[i].set >= 0 && rows[i - 1].set >= 0) all.push_back(rows[i].t - rows[i - 1].t);
      }
    }
    if (!all.empty()) {
      std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
      out->median_step = all[all.size() / 2];
    }
  }
  const double max_step = d.max_gap_factor * out->median_step;
  int gaps = 0;
  LoadMessage first_gap;
  // Segments: maximal runs of consecutive rows of one record with one set, no gap.
  int dropped_short = 0;
  LoadMessage first_short;
  for (int rec = 0; rec < static_cast<int>(records.size()); ++rec) {
    const auto& rows = records[rec];
    std::size_t i = 0;
    while (i < rows.size()) {
      if (rows[i].set < 0) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j + 1 < rows.size() && rows[j + 1].set == rows[i].set) {
        if (out->median_step > 0 && rows[j + 1].t - rows[j].t > max_step) {
          if (gaps++ == 0) first_gap = table.Where(rows[j + 1].row, c_time, "");
          break;
        }
        ++j;
      }
      const int T = static_cast<int>(j - i + 1);
      if (T < d.min_segment_samples) {
        if (dropped_short++ == 0) first_short = table.Where(rows[i].row, -1, "");
      } else {
        Segment s;
        s.record = rec;
        s.validation = rows[i].set == 1;
        s.t.resize(T);
        s.u.resize(T, m);
        s.y.resize(T, p);
        for (int k = 0; k < T; ++k) {
          const int r = rows[i + k].row;
          s.t[k] = rows[i + k].t;
          for (int a = 0; a < m; ++a) s.u(k, a) = table.at(r, c_in[a]);
          for (int a = 0; a < p; ++a) s.y(k, a) = table.at(r, c_out[a]);
        }
        s.first_line = table.line[rows[i].row];
        s.last_line = table.line[rows[j].row];
        out->segments.push_back(std::move(s));
      }
      i = j + 1;
    }
  }
  if (dropped_short > 0) {
    LoadMessage w = first_short;
    w.warning = true;
    w.message = std::to_string(dropped_short) +
                " segment(s) shorter than data.min_segment_samples = " +
                std::to_string(d.min_segment_samples) + " samples were dropped (first starts here)";
    warnings->push_back(w);
  }
  if (gaps > 0) {
    LoadMessage w = first_gap;
    w.warning = true;
    std::ostringstream os;
    os << gaps << " gap(s) longer than data.max_gap_factor x the median step (" << max_step
       << " s) cut their segments (first here)";
    w.message = os.str();
    warnings->push_back(w);
  }
  Detrend(config, table.file, out, errors);
  if (!final_checks) return errors->size() == errors_before;
  CheckDataset(config, table, out, errors, warnings);
  return errors->size() == errors_before;
}

}  // namespace safeqp::ident
