// Reading of replay configs (schema: scenarios/README.md, "Replay configs").
#include <cmath>

#include "safeqp/ident/replay.h"
#include "safeqp/ident/yaml_reader.h"

namespace safeqp::ident {

const EnumNames<ReplayConfig::Rate>& RateNames() {
  using R = ReplayConfig::Rate;
  static const EnumNames<R> names = {
      {"backward", R::kBackward}, {"forward", R::kForward}, {"central", R::kCentral}};
  return names;
}

const EnumNames<ReplayConfig::Initial>& InitialNames() {
  using I = ReplayConfig::Initial;
  static const EnumNames<I> names = {{"rest", I::kRest}, {"steady", I::kSteady}};
  return names;
}

const EnumNames<ReplayModelSpec::Kind>& ReplayModelKindNames() {
  using K = ReplayModelSpec::Kind;
  static const EnumNames<K> names = {
      {"paper", K::kPaper}, {"ideal", K::kIdeal}, {"file", K::kFile}};
  return names;
}

const char* ToString(ReplayModelSpec::Kind k) { return EnumToString(ReplayModelKindNames(), k); }

const char* ToString(ReplayConfig::Rate r) { return EnumToString(RateNames(), r); }

const char* ToString(ReplayConfig::Initial i) { return EnumToString(InitialNames(), i); }

namespace {

ConfigPlace Place(const YamlValue& v) { return {v.line, v.column, v.path}; }

bool Positive(YamlReader& r, const YamlValue& v, double* out) {
  if (!r.Number(v, out)) return false;
  if (!(*out > 0) || !std::isfinite(*out)) {
    r.Error(v, "must be a finite number > 0");
    return false;
  }
  return true;
}

/// A list of dim column names (the axes of one signal).
void Columns(YamlReader& r, const YamlFields& f, const YamlValue& parent, const char* key,
             std::vector<std::string>* out) {
  if (const YamlValue* v = r.Required(f, parent, key)) {
    if (r.StringList(*v, out) && (out->size() < 2 || out->size() > 3)) {
      r.Error(*v, "needs 2 or 3 column names (one per axis), got " + std::to_string(out->size()));
    }
  }
}

void Grid(YamlReader& r, const YamlValue& v, std::vector<double>* out) {
  std::vector<YamlValue> items;
  if (!r.Sequence(v, &items)) return;
  if (items.empty()) r.Error(v, "needs at least one value");
  for (const YamlValue& it : items) {
    double x;
    if (Positive(r, it, &x)) out->push_back(x);
  }
}

}  // namespace

bool ReadReplayConfig(const std::string& path, ReplayConfig* out,
                      std::vector<LoadMessage>* errors) {
  *out = ReplayConfig();
  out->config_file = path;
  const std::string dir = DirOf(path);
  YamlReader r(path);
  YamlValue root;
  YamlFields top;
  if (!r.LoadFile(path, &root) ||
      !r.Mapping(root,
                 {"log", "agents", "controller", "safety", "initial_state", "max_gap",
                  "agree_tolerance", "phases", "models", "search"},
                 &top)) {
    *errors = r.errors();
    return false;
  }
  if (const YamlValue* lv = r.Required(top, root, "log")) {
    out->log_place = Place(*lv);
    YamlFields f;
    if (r.Mapping(*lv,
                  {"file", "delimiter", "time", "agent", "phase", "position", "reference",
                   "command", "safe_velocity", "D_s", "alpha_V"},
                  &f)) {
      if (const YamlValue* v = r.Required(f, *lv, "file")) {
        if (r.String(*v, &out->log_file)) out->log_file = Resolve(dir, out->log_file);
      }
      if (const YamlValue* v = r.Find(f, "delimiter")) {
        r.EnumOf(*v, DelimiterNames(), &out->delimiter);
      }
      if (const YamlValue* v = r.Find(f, "time")) r.String(*v, &out->time);
      if (const YamlValue* v = r.Find(f, "agent")) r.String(*v, &out->agent);
      if (const YamlValue* v = r.Find(f, "phase")) r.String(*v, &out->phase);
      Columns(r, f, *lv, "position", &out->position);
      Columns(r, f, *lv, "reference", &out->reference);
      Columns(r, f, *lv, "command", &out->command);
      Columns(r, f, *lv, "safe_velocity", &out->safe_velocity);
      const std::size_t n = out->position.size();
      for (const char* key : {"reference", "command", "safe_velocity"}) {
        const YamlValue* v = r.Find(f, key);
        const auto& cols = std::string(key) == "reference" ? out->reference
                           : std::string(key) == "command" ? out->command
                                                           : out->safe_velocity;
        if (v && n >= 2 && cols.size() >= 2 && cols.size() != n) {
          r.Error(*v, "needs as many columns as position (" + std::to_string(n) + "), got " +
                          std::to_string(cols.size()));
        }
      }
      if (const YamlValue* v = r.Find(f, "D_s")) r.String(*v, &out->D_s_column);
      if (const YamlValue* v = r.Find(f, "alpha_V")) r.String(*v, &out->alpha_column);
    }
  }
  if (const YamlValue* v = r.Required(top, root, "agents")) {
    out->agents_place = Place(*v);
    long n;
    if (r.Int(*v, &n)) {
      if (n < 2 || n > 1000) {
        r.Error(*v, "must be an integer in [2, 1000] (the agents in every sample of the log)");
      } else {
        out->agents = static_cast<int>(n);
      }
    }
  }
  if (const YamlValue* cv = r.Find(top, "controller")) {
    YamlFields f;
    if (r.Mapping(*cv, {"gain", "reference_rate", "error_limit"}, &f)) {
      if (const YamlValue* v = r.Find(f, "gain")) Positive(r, *v, &out->gain);
      if (const YamlValue* v = r.Find(f, "reference_rate")) {
        r.EnumOf(*v, RateNames(), &out->reference_rate);
      }
      if (const YamlValue* v = r.Find(f, "error_limit")) {
        if (r.Number(*v, &out->error_limit) &&
            !(out->error_limit >= 0 && std::isfinite(out->error_limit))) {
          r.Error(*v, "must be a finite number >= 0 (m; 0 = no clamp)");
        }
      }
    }
  }
  if (const YamlValue* sv = r.Find(top, "safety")) {
    YamlFields f;
    if (r.Mapping(*sv, {"D", "D_s", "delta", "alpha_V"}, &f)) {
      if (const YamlValue* v = r.Find(f, "D")) Positive(r, *v, &out->D);
      if (const YamlValue* v = r.Find(f, "D_s")) Positive(r, *v, &out->D_s);
      if (const YamlValue* v = r.Find(f, "delta")) Positive(r, *v, &out->delta);
      if (const YamlValue* v = r.Find(f, "alpha_V")) Positive(r, *v, &out->alpha_V);
      if (out->D_s <= out->D) {
        r.Error(sv->line, sv->column, "safety.D_s", "must be > D (" + std::to_string(out->D) + ")");
      }
    }
  }
  if (const YamlValue* v = r.Find(top, "initial_state")) {
    r.EnumOf(*v, InitialNames(), &out->initial_state);
  }
  if (const YamlValue* v = r.Find(top, "max_gap")) Positive(r, *v, &out->max_gap);
  if (const YamlValue* v = r.Find(top, "agree_tolerance")) Positive(r, *v, &out->agree_tolerance);
  if (const YamlValue* pv = r.Required(top, root, "phases")) {
    std::vector<YamlValue> items;
    if (r.Sequence(*pv, &items)) {
      if (items.empty()) r.Error(*pv, "needs at least one phase");
      for (const YamlValue& it : items) {
        YamlFields f;
        if (!r.Mapping(it, {"name", "value", "filter", "n_p", "c_K", "c_P"}, &f)) continue;
        ReplayPhaseSpec p;
        p.place = Place(it);
        if (const YamlValue* v = r.Required(f, it, "name")) r.String(*v, &p.name);
        if (const YamlValue* v = r.Required(f, it, "value")) r.Number(*v, &p.value);
        if (const YamlValue* v = r.Required(f, it, "filter")) {
          static const EnumNames<FilterType> replayed =
              NamesFrom({FilterType::kRp, FilterType::kRprf}, safeqp::ToString);
          r.EnumOf(*v, replayed, &p.filter);
        }
        for (const char* key : {"n_p", "c_K", "c_P"}) {
          const YamlValue* v = r.Find(f, key);
          if (v && p.filter != FilterType::kRprf)
            r.Error(*v, std::string(key) + " applies to filter: rprf only");
        }
        if (const YamlValue* v = r.Find(f, "n_p")) {
          long n;
          if (r.Int(*v, &n)) {
            if (n < 5 || n > 101 || n % 2 == 0) {
              r.Error(*v, "must be an odd integer in [5, 101] (rows of the polygon basis A^r)");
            } else {
              p.n_p = static_cast<int>(n);
            }
          }
        }
        if (const YamlValue* v = r.Find(f, "c_K")) Positive(r, *v, &p.c_K);
        if (const YamlValue* v = r.Find(f, "c_P")) Positive(r, *v, &p.c_P);
        for (const ReplayPhaseSpec& q : out->phases) {
          if (q.name == p.name) r.Error(it, "phase name '" + p.name + "' is used twice");
          if (q.value == p.value)
            r.Error(it, "phase value " + std::to_string(p.value) + " is used twice");
        }
        out->phases.push_back(p);
      }
    }
  }
  if (const YamlValue* mv = r.Required(top, root, "models")) {
    std::vector<YamlValue> items;
    if (r.Sequence(*mv, &items)) {
      if (items.empty()) r.Error(*mv, "needs at least one model");
      for (const YamlValue& it : items) {
        YamlFields f;
        if (!r.Mapping(it, {"name", "type", "file"}, &f)) continue;
        ReplayModelSpec m;
        m.place = Place(it);
        if (const YamlValue* v = r.Required(f, it, "name")) r.String(*v, &m.name);
        if (const YamlValue* v = r.Required(f, it, "type"))
          r.EnumOf(*v, ReplayModelKindNames(), &m.kind);
        const YamlValue* fv = r.Find(f, "file");
        if (m.kind == ReplayModelSpec::Kind::kFile) {
          if (!fv)
            r.Error(it.line, it.column, it.path, "type file needs 'file' (a linear model file)");
        } else if (fv) {
          r.Error(*fv, "file applies to type: file only");
        }
        if (fv && r.String(*fv, &m.file)) m.file = Resolve(dir, m.file);
        for (const ReplayModelSpec& q : out->models) {
          if (q.name == m.name) r.Error(it, "model name '" + m.name + "' is used twice");
        }
        out->models.push_back(m);
      }
    }
  }
  if (const YamlValue* sv = r.Find(top, "search")) {
    YamlFields f;
    if (r.Mapping(*sv, {"D_s", "alpha_V"}, &f)) {
      const YamlValue* a = r.Required(f, *sv, "D_s");
      const YamlValue* b = r.Required(f, *sv, "alpha_V");
      if (a) Grid(r, *a, &out->search_D_s);
      if (b) Grid(r, *b, &out->search_alpha_V);
      for (double ds : out->search_D_s) {
        if (a && ds <= out->D)
          r.Error(*a, "every D_s must be > safety.D (" + std::to_string(out->D) + ")");
        if (ds <= out->D) break;
      }
    }
  }
  *errors = r.errors();
  return errors->empty();
}

bool AddReplayModel(const std::string& spec, ReplayConfig* config, std::string* why) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
    *why = "--model '" + spec + "': expected NAME=FILE, NAME=paper or NAME=ideal";
    return false;
  }
  ReplayModelSpec m;
  m.name = spec.substr(0, eq);
  const std::string rhs = spec.substr(eq + 1);
  // NAME=paper, NAME=ideal; anything else names a model file.
  if (!StringToEnum(ReplayModelKindNames(), rhs, &m.kind)) m.kind = ReplayModelSpec::Kind::kFile;
  if (m.kind == ReplayModelSpec::Kind::kFile) m.file = rhs;
  m.place.path = "--model " + spec;
  for (const ReplayModelSpec& q : config->models) {
    if (q.name == m.name) {
      *why = "--model '" + spec + "': the config already has a model named '" + m.name + "'";
      return false;
    }
  }
  config->models.push_back(m);
  return true;
}

}  // namespace safeqp::ident
