#include "safeqp/ident/model_file.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "safeqp/core/actuation.h"
#include "safeqp/core/problem.h"
#include "safeqp/ident/yaml_reader.h"

namespace safeqp::ident {

bool ReadModelFile(const std::string& path, LinearModelFile* out,
                   std::vector<LoadMessage>* errors) {
  YamlReader r(path);
  YamlValue root;
  YamlFields f;
  bool ok =
      r.LoadFile(path, &root) && r.Mapping(root, {"name", "description", "A", "B", "C", "D"}, &f);
  if (ok) {
    if (const YamlValue* v = r.Find(f, "name")) ok = r.String(*v, &out->name) && ok;
    if (const YamlValue* v = r.Find(f, "description")) ok = r.String(*v, &out->description) && ok;
    const YamlValue* vA = r.Required(f, root, "A");
    const YamlValue* vB = r.Required(f, root, "B");
    const YamlValue* vC = r.Required(f, root, "C");
    ok = vA && vB && vC && ok;
    if (const YamlValue* vD = r.Find(f, "D")) {
      r.Error(
          *vD,
          "a direct feedthrough D is not part of an actuation model (z' = A z + B v*, v = C z); "
          "a model identified with model.feedthrough is for analysis, not for scenarios");
      ok = false;
    }
    if (vA) ok = r.Rows(*vA, &out->A) && ok;
    if (vB) ok = r.Rows(*vB, &out->B) && ok;
    if (vC) ok = r.Rows(*vC, &out->C) && ok;
    if (ok) {
      const Problems ps = ValidateLinear(out->A, out->B, out->C, static_cast<int>(out->C.rows()));
      for (const Problem& p : ps) {
        if (p.message.rfind("not Hurwitz", 0) == 0) continue;  // reported by verification
        const YamlValue* at = p.path == "A" ? vA : p.path == "B" ? vB : vC;
        r.Error(*at, p.message);
        ok = false;
      }
    }
  }
  *errors = r.errors();
  return ok && errors->empty();
}

bool WriteModelFile(const std::string& path, const LinearModelFile& model,
                    const std::string& comment, std::string* error) {
  std::ostringstream os;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) os << "# " << line << "\n";
  auto quote = [](const std::string& s) {
    std::string q = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') q += '\\';
      q += c == '\n' ? ' ' : c;
    }
    return q + "\"";
  };
  if (!model.name.empty()) os << "name: " << quote(model.name) << "\n";
  if (!model.description.empty()) os << "description: " << quote(model.description) << "\n";
  auto matrix = [&](const char* key, const Eigen::MatrixXd& m) {
    os << key << ":\n";
    for (int i = 0; i < m.rows(); ++i) {
      os << "  - [";
      for (int j = 0; j < m.cols(); ++j) {
        // -0 as 0; 17 digits read back to the same double.
        os << (j ? ", " : "") << FormatNumber(m(i, j) == 0.0 ? 0.0 : m(i, j), 17);
      }
      os << "]\n";
    }
  };
  matrix("A", model.A);
  matrix("B", model.B);
  matrix("C", model.C);
  if (model.D.size() > 0) matrix("D", model.D);
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) {
      *error = "cannot create " + tmp;
      return false;
    }
    f << os.str();
    f.flush();
    if (!f) {
      *error = "cannot write " + tmp;
      std::remove(tmp.c_str());
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    *error = "cannot rename " + tmp + " to " + path;
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

}  // namespace safeqp::ident
