#include "safeqp/ident/ident_config.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include "safeqp/ident/yaml_reader.h"

namespace safeqp::ident {

const EnumNames<DataConfig::Detrend>& DetrendNames() {
  using D = DataConfig::Detrend;
  static const EnumNames<D> names = {
      {"none", D::kNone}, {"mean", D::kMean}, {"linear", D::kLinear}};
  return names;
}

const EnumNames<DataConfig::Format>& DataFormatNames() {
  using F = DataConfig::Format;
  static const EnumNames<F> names = {{"text", F::kText}, {"hdf5", F::kHdf5}};
  return names;
}

const EnumNames<DataConfig::OutputKind>& OutputKindNames() {
  using K = DataConfig::OutputKind;
  static const EnumNames<K> names = {{"velocity", K::kVelocity}, {"position", K::kPosition}};
  return names;
}

const EnumNames<DataConfig::OnNan>& OnNanNames() {
  using N = DataConfig::OnNan;
  static const EnumNames<N> names = {{"drop", N::kDrop}, {"error", N::kError}};
  return names;
}

const EnumNames<SplitConfig::By>& SplitByNames() {
  using B = SplitConfig::By;
  static const EnumNames<B> names = {
      {"none", B::kNone}, {"filter", B::kFilter}, {"record", B::kRecord}, {"time", B::kTime}};
  return names;
}

const EnumNames<ModelConfig::Selection>& SelectionNames() {
  using S = ModelConfig::Selection;
  static const EnumNames<S> names = {
      {"bic", S::kBic}, {"aic", S::kAic}, {"validation", S::kValidation}};
  return names;
}

const EnumNames<ModelConfig::Structure>& StructureNames() {
  using S = ModelConfig::Structure;
  static const EnumNames<S> names = {{"coupled", S::kCoupled}, {"diagonal", S::kDiagonal}};
  return names;
}

const char* ToString(DataConfig::Detrend x) { return EnumToString(DetrendNames(), x); }
const char* ToString(DataConfig::Format x) { return EnumToString(DataFormatNames(), x); }
const char* ToString(DataConfig::OutputKind x) { return EnumToString(OutputKindNames(), x); }
const char* ToString(DataConfig::OnNan x) { return EnumToString(OnNanNames(), x); }
const char* ToString(SplitConfig::By x) { return EnumToString(SplitByNames(), x); }
const char* ToString(ModelConfig::Selection x) { return EnumToString(SelectionNames(), x); }
const char* ToString(ModelConfig::Structure x) { return EnumToString(StructureNames(), x); }

std::vector<std::string> RowFilter::Columns() const {
  std::vector<std::string> out;
  for (const auto& conj : any_of) {
    for (const Cond& c : conj) {
      if (std::find(out.begin(), out.end(), c.column) == out.end()) out.push_back(c.column);
    }
  }
  return out;
}

bool ParseRowFilter(const std::string& text, RowFilter* out, std::string* why) {
  *out = RowFilter();
  out->text = text;
  std::size_t i = 0;
  auto skip = [&] {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  };
  auto fail = [&](const std::string& what) {
    *why = "at character " + std::to_string(i + 1) + " of \"" + text + "\": " + what +
           " (a filter is 'COLUMN OP NUMBER' terms, OP one of == != < <= > >=, joined by 'and' / "
           "'or')";
    return false;
  };
  auto word = [&](const char* w1, const char* w2) {
    skip();
    for (const char* w : {w1, w2}) {
      const std::size_t n = std::char_traits<char>::length(w);
      if (text.compare(i, n, w) == 0) {
        const bool alpha = std::isalpha(static_cast<unsigned char>(w[0]));
        if (alpha && i + n < text.size() &&
            (std::isalnum(static_cast<unsigned char>(text[i + n])) || text[i + n] == '_')) {
          continue;
        }
        i += n;
        return true;
      }
    }
    return false;
  };
  std::vector<RowFilter::Cond> conj;
  for (;;) {
    skip();
    const std::size_t start = i;
    while (i < text.size() &&
           (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_' || text[i] == '.' ||
            text[i] == '[' || text[i] == ']')) {
      ++i;
    }
    if (i == start) return fail("expected a column name");
    RowFilter::Cond c;
    c.column = text.substr(start, i - start);
    skip();
    using Op = RowFilter::Cond::Op;
    const std::pair<const char*, Op> ops[] = {{"==", Op::kEq}, {"!=", Op::kNe}, {"<=", Op::kLe},
                                              {">=", Op::kGe}, {"<", Op::kLt},  {">", Op::kGt}};
    bool found = false;
    for (const auto& [s, op] : ops) {
      const std::size_t n = std::char_traits<char>::length(s);
      if (text.compare(i, n, s) == 0) {
        c.op = op;
        i += n;
        found = true;
        break;
      }
    }
    if (!found) return fail("expected a comparison operator");
    skip();
    const char* b = text.c_str() + i;
    char* e = nullptr;
    c.value = std::strtod(b, &e);
    if (e == b) return fail("expected a number");
    i += static_cast<std::size_t>(e - b);
    conj.push_back(c);
    skip();
    if (i >= text.size()) break;
    if (word("and", "&&")) continue;
    if (word("or", "||")) {
      out->any_of.push_back(conj);
      conj.clear();
      continue;
    }
    return fail("expected 'and', 'or' or the end");
  }
  out->any_of.push_back(conj);
  return true;
}

namespace {

bool Filter(YamlReader& r, const YamlValue& v, RowFilter* out) {
  std::string s, why;
  if (!r.String(v, &s)) return false;
  if (!ParseRowFilter(s, out, &why)) {
    r.Error(v, why);
    return false;
  }
  return true;
}

}  // namespace

bool ReadIdentConfig(const std::string& path, IdentConfig* out, std::vector<LoadMessage>* errors,
                     std::vector<LoadMessage>* warnings) {
  *out = IdentConfig();
  out->config_file = path;
  const std::string dir = DirOf(path);
  YamlReader r(path);
  YamlValue root;
  YamlFields top;
  if (!r.LoadFile(path, &root) ||
      !r.Mapping(root, {"data", "split", "model", "compare", "dc_gain_tolerance"}, &top)) {
    *errors = r.errors();
    return false;
  }
  // data
  if (const YamlValue* dv = r.Required(top, root, "data")) {
    YamlFields f;
    if (r.Mapping(*dv,
                  {"file", "format", "delimiter", "run", "time", "rate", "inputs", "outputs",
                   "output_kind", "record", "filter", "on_nan", "max_gap_factor",
                   "min_segment_samples", "columns", "detrend", "units"},
                  &f)) {
      DataConfig& d = out->data;
      if (const YamlValue* v = r.Required(f, *dv, "file")) {
        // One file, or a list (each file its own records).
        if (v->node.IsSequence()) {
          if (r.StringList(*v, &d.files) && d.files.empty()) r.Error(*v, "needs at least one file");
        } else {
          d.files.emplace_back();
          if (!r.String(*v, &d.files.back())) d.files.clear();
        }
        for (std::string& file : d.files) file = Resolve(dir, file);
        if (!d.files.empty()) d.file = d.files[0];
      }
      if (const YamlValue* v = r.Find(f, "columns")) {
        if (r.StringList(*v, &d.columns) && d.columns.empty())
          r.Error(*v, "needs the name of every column of the headerless file");
      }
      if (const YamlValue* v = r.Find(f, "detrend")) {
        r.EnumOf(*v, DetrendNames(), &d.detrend);
        d.detrend_line = v->line;
        d.detrend_column = v->column;
      }
      if (const YamlValue* v = r.Find(f, "units")) {
        YamlFields uf;
        if (r.Mapping(*v, {"inputs", "outputs", "time"}, &uf)) {
          if (const YamlValue* x = r.Find(uf, "inputs")) r.String(*x, &d.input_unit);
          if (const YamlValue* x = r.Find(uf, "outputs")) r.String(*x, &d.output_unit);
          if (const YamlValue* x = r.Find(uf, "time")) r.String(*x, &d.time_unit);
        }
      }
      std::string format = "auto";
      if (const YamlValue* v = r.Find(f, "format")) {
        std::vector<std::string> formats = {format};
        for (const EnumName<DataConfig::Format>& e : DataFormatNames()) formats.push_back(e.name);
        r.Enum(*v, formats, &format);
      }
      if (!StringToEnum(DataFormatNames(), format, &d.format)) {  // auto
        const std::string& fn = d.file;
        auto ends = [&](const std::string& s) {
          return fn.size() >= s.size() && fn.compare(fn.size() - s.size(), s.size(), s) == 0;
        };
        d.format = ends(".h5") || ends(".hdf5") || ends(".he5") ? DataConfig::Format::kHdf5
                                                                : DataConfig::Format::kText;
      }
      if (const YamlValue* v = r.Find(f, "delimiter")) {
        r.EnumOf(*v, DelimiterNames(), &d.delimiter);
        if (d.format == DataConfig::Format::kHdf5)
          r.Error(*v, "delimiter applies to text data only");
      }
      if (const YamlValue* v = r.Find(f, "columns"); v && d.format == DataConfig::Format::kHdf5) {
        r.Error(*v, "columns (a headerless text file's names) applies to text data only");
      }
      if (const YamlValue* v = r.Find(f, "run")) {
        r.String(*v, &d.run);
        if (d.format != DataConfig::Format::kHdf5) r.Error(*v, "run applies to hdf5 traces only");
      }
      const YamlValue* vt = r.Find(f, "time");
      const YamlValue* vr = r.Find(f, "rate");
      if (vt && vr) r.Error(*vr, "give either time (a column) or rate (Hz), not both");
      if (!vt && !vr) {
        if (d.format == DataConfig::Format::kHdf5) {
          d.time = "t";
        } else {
          r.Error(dv->line, dv->column, "data.time",
                  "missing required key 'time' (a time column, s) or 'rate' (Hz)");
        }
      }
      if (vt) r.String(*vt, &d.time);
      if (vr && r.Number(*vr, &d.rate) && !(d.rate > 0)) r.Error(*vr, "must be > 0 (Hz)");
      if (const YamlValue* v = r.Required(f, *dv, "inputs")) r.StringList(*v, &d.inputs);
      if (const YamlValue* v = r.Required(f, *dv, "outputs")) r.StringList(*v, &d.outputs);
      if (const YamlValue* v = r.Find(f, "output_kind")) {
        r.EnumOf(*v, OutputKindNames(), &d.output_kind);
      }
      if (const YamlValue* v = r.Find(f, "record")) r.String(*v, &d.record);
      if (const YamlValue* v = r.Find(f, "filter")) Filter(r, *v, &d.filter);
      if (const YamlValue* v = r.Find(f, "on_nan")) {
        r.EnumOf(*v, OnNanNames(), &d.on_nan);
      }
      if (const YamlValue* v = r.Find(f, "max_gap_factor")) {
        if (r.Number(*v, &d.max_gap_factor) && !(d.max_gap_factor > 1)) r.Error(*v, "must be > 1");
      }
      if (const YamlValue* v = r.Find(f, "min_segment_samples")) {
        long n;
        if (r.Int(*v, &n)) {
          if (n < 3 || n > 1000000) {
            r.Error(*v, "must be an integer in [3, 1000000]");
          } else {
            d.min_segment_samples = static_cast<int>(n);
          }
        }
      }
    }
  }
  // split
  if (const YamlValue* sv = r.Find(top, "split")) {
    YamlFields f;
    if (r.Mapping(*sv,
                  {"by", "estimation", "validation", "validation_records", "estimation_fraction"},
                  &f)) {
      SplitConfig& s = out->split;
      s.by = SplitConfig::By::kNone;
      if (const YamlValue* v = r.Required(f, *sv, "by")) r.EnumOf(*v, SplitByNames(), &s.by);
      auto only = [&](const char* key, SplitConfig::By want) {
        const YamlValue* v = r.Find(f, key);
        if (v && s.by != want)
          r.Error(*v, std::string(key) + " applies to split.by: " + ToString(want) + " only");
        return s.by == want ? v : nullptr;
      };
      if (s.by == SplitConfig::By::kFilter) {
        if (const YamlValue* v = r.Required(f, *sv, "estimation")) Filter(r, *v, &s.estimation);
        if (const YamlValue* v = r.Required(f, *sv, "validation")) Filter(r, *v, &s.validation);
      } else {
        only("estimation", SplitConfig::By::kFilter);
        only("validation", SplitConfig::By::kFilter);
      }
      if (s.by == SplitConfig::By::kRecord) {
        if (const YamlValue* v = r.Required(f, *sv, "validation_records")) {
          std::vector<YamlValue> items;
          if (v->node.IsScalar())
            items.push_back(*v);
          else
            r.Sequence(*v, &items);
          for (const YamlValue& it : items) {
            double x;
            if (r.Number(it, &x)) s.validation_records.push_back(x);
          }
        }
        if (out->data.record.empty()) {
          r.Error(sv->line, sv->column, "split.by",
                  "split by record needs data.record (the record column)");
        }
      } else {
        only("validation_records", SplitConfig::By::kRecord);
      }
      if (const YamlValue* v = only("estimation_fraction", SplitConfig::By::kTime)) {
        if (r.Number(*v, &s.estimation_fraction) &&
            !(s.estimation_fraction > 0 && s.estimation_fraction < 1)) {
          r.Error(*v, "must be in (0, 1)");
        }
      }
    }
  }
  // model
  if (const YamlValue* mv = r.Find(top, "model")) {
    YamlFields f;
    if (r.Mapping(*mv,
                  {"name", "description", "order", "select", "selection", "structure", "dc_gain",
                   "offset", "criterion", "horizon", "max_iterations", "starts", "start_iterations",
                   "threads", "function_tolerance", "min_damping_rate", "delay", "delay_pade_order",
                   "feedthrough"},
                  &f)) {
      ModelConfig& m = out->model;
      if (const YamlValue* v = r.Find(f, "name")) r.String(*v, &m.name);
      if (const YamlValue* v = r.Find(f, "description")) r.String(*v, &m.description);
      if (const YamlValue* v = r.Find(f, "order")) {
        long lo = 0, hi = 0;
        bool ok = false;
        if (v->node.IsSequence()) {
          std::vector<YamlValue> items;
          r.Sequence(*v, &items);
          if (items.size() != 2) {
            r.Error(*v, "a range of orders is [min, max]");
          } else {
            ok = r.Int(items[0], &lo) && r.Int(items[1], &hi);
          }
        } else {
          ok = r.Int(*v, &lo);
          hi = lo;
        }
        if (ok && (lo < 1 || hi < lo || hi > 30)) {
          r.Error(*v,
                  "order (number of states) must be an integer 1..30, a range [min, max] with min "
                  "<= max");
        } else if (ok) {
          m.order_min = static_cast<int>(lo);
          m.order_max = static_cast<int>(hi);
        }
      }
      // `select` (`selection` is the older spelling of the same key).
      const YamlValue* sel = r.Find(f, "select");
      if (const YamlValue* old = r.Find(f, "selection")) {
        if (sel)
          r.Error(*old, "give either select or selection (the same key), not both");
        else
          sel = old;
      }
      if (const YamlValue* v = sel) {
        r.EnumOf(*v, SelectionNames(), &m.selection);
      }
      if (const YamlValue* v = r.Find(f, "structure")) {
        r.EnumOf(*v, StructureNames(), &m.structure);
      }
      if (const YamlValue* v = r.Find(f, "dc_gain")) {
        std::string s;
        if (r.Enum(*v, {"free", "unit"}, &s)) m.unit_dc_gain = s == "unit";
      }
      if (const YamlValue* v = r.Find(f, "feedthrough")) {
        r.Bool(*v, &m.feedthrough);
        if (m.feedthrough && m.unit_dc_gain)
          r.Error(*v, "a feedthrough D and dc_gain: unit (C A^-1 B = -I) exclude each other");
      }
      // v* and v of one dimension: Assumption 1 and the per-axis structure need ny = nu.
      const std::size_t nu = out->data.inputs.size(), ny = out->data.outputs.size();
      if (nu > 0 && ny > 0 && nu != ny) {
        const std::string dims =
            " (" + std::to_string(nu) + " inputs, " + std::to_string(ny) + " outputs)";
        if (const YamlValue* v = r.Find(f, "dc_gain"); v && m.unit_dc_gain)
          r.Error(*v, "dc_gain: unit (C A^-1 B = -I) needs as many outputs as inputs" + dims);
        if (const YamlValue* v = r.Find(f, "structure");
            v && m.structure == ModelConfig::Structure::kDiagonal)
          r.Error(*v, "structure: diagonal needs as many outputs as inputs" + dims);
      }
      if (const YamlValue* v = r.Find(f, "offset")) {
        std::string s;
        if (r.Enum(*v, {"none", "velocity"}, &s)) m.offset = s == "velocity";
      }
      if (const YamlValue* v = r.Find(f, "criterion")) {
        std::string s;
        if (r.Enum(*v, {"position", "increment"}, &s)) m.increments = s == "increment";
        if (out->data.output_kind != DataConfig::OutputKind::kPosition) {
          r.Error(*v, "criterion applies to position outputs (data.output_kind: position) only");
        }
      }
      if (const YamlValue* v = r.Find(f, "horizon")) {
        long n;
        if (r.Int(*v, &n)) {
          if (n < 2 || n > 200)
            r.Error(*v, "must be an integer in [2, 200]");
          else
            m.horizon = static_cast<int>(n);
        }
      }
      if (const YamlValue* v = r.Find(f, "max_iterations")) {
        long n;
        if (r.Int(*v, &n)) {
          if (n < 0 || n > 100000)
            r.Error(*v, "must be an integer in [0, 100000]");
          else
            m.max_iterations = static_cast<int>(n);
        }
      }
      if (const YamlValue* v = r.Find(f, "starts")) {
        long n;
        if (r.Int(*v, &n)) {
          if (n < 1 || n > 8)
            r.Error(*v, "must be an integer in [1, 8] (initial points per order)");
          else
            m.starts = static_cast<int>(n);
        }
      }
      if (const YamlValue* v = r.Find(f, "start_iterations")) {
        long n;
        if (r.Int(*v, &n)) {
          if (n < 0 || n > 100000)
            r.Error(*v, "must be an integer in [0, 100000] (0: every start to the end)");
          else
            m.start_iterations = static_cast<int>(n);
        }
      }
      if (const YamlValue* v = r.Find(f, "threads")) {
        long n;
        if (r.Int(*v, &n)) {
          if (n < 1 || n > 256)
            r.Error(*v, "must be an integer in [1, 256]");
          else
            m.threads = static_cast<int>(n);
        }
      }
      if (const YamlValue* v = r.Find(f, "function_tolerance")) {
        if (r.Number(*v, &m.function_tolerance) && !(m.function_tolerance > 0))
          r.Error(*v, "must be > 0");
      }
      if (const YamlValue* v = r.Find(f, "min_damping_rate")) {
        if (r.Number(*v, &m.min_damping_rate) && !(m.min_damping_rate >= 0))
          r.Error(*v, "must be >= 0 (1/s)");
      }
      if (const YamlValue* v = r.Find(f, "delay")) {
        long lo = 0, hi = 0;
        bool ok = false;
        if (v->node.IsSequence()) {
          std::vector<YamlValue> items;
          r.Sequence(*v, &items);
          if (items.size() != 2) {
            r.Error(*v, "a range of delays is [min, max] (samples)");
          } else {
            ok = r.Int(items[0], &lo) && r.Int(items[1], &hi);
          }
        } else {
          ok = r.Int(*v, &lo);
          hi = lo;
        }
        if (ok && (lo < 0 || hi < lo || hi > 1000)) {
          r.Error(*v,
                  "delay (samples) must be an integer 0..1000 (fixed) or a range [min, max] with "
                  "min <= max (fitted)");
        } else if (ok) {
          m.delay_min = static_cast<int>(lo);
          m.delay_max = static_cast<int>(hi);
          m.delay_line = v->line;
          m.delay_column = v->column;
        }
      }
      if (const YamlValue* v = r.Find(f, "delay_pade_order")) {
        long n;
        if (r.Int(*v, &n)) {
          if (n < 1 || n > 8)
            r.Error(*v, "must be an integer in [1, 8] (Pade order of the written dead time)");
          else
            m.delay_pade_order = static_cast<int>(n);
        }
      }
    }
  }
  if (const YamlValue* v = r.Find(top, "compare")) {
    std::vector<std::string> files;
    if (r.StringList(*v, &files)) {
      for (const std::string& file : files) out->compare.push_back(Resolve(dir, file));
    }
  }
  if (const YamlValue* v = r.Find(top, "dc_gain_tolerance")) {
    if (r.Number(*v, &out->dc_gain_tolerance) && !(out->dc_gain_tolerance >= 0))
      r.Error(*v, "must be >= 0");
  }
  *errors = r.errors();
  *warnings = r.warnings();
  return errors->empty();
}

}  // namespace safeqp::ident
