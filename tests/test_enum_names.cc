// Enumerator names (core/enum_names.h): every table names each enumerator
// once, printing and reading agree (StringToEnum(ToString(v)) == v), unknown
// names are refused, and the names are the words files and outputs use.
#include <catch2/catch.hpp>
#include <set>
#include <string>

#include "safeqp/core/actuation.h"
#include "safeqp/core/barrier.h"
#include "safeqp/core/command.h"
#include "safeqp/core/enum_names.h"
#include "safeqp/core/neighbor_culling.h"
#include "safeqp/core/run_status.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/core/sweep.h"
#ifdef SAFEQP_WITH_IDENT
#include "safeqp/ident/fit.h"
#include "safeqp/ident/ident_config.h"
#include "safeqp/ident/log_table.h"
#include "safeqp/ident/replay.h"
#endif

namespace {

using safeqp::EnumNames;

// The table's names joined by ',' after checking it round-trips.
template <typename T>
std::string CheckTable(const EnumNames<T>& table) {
  std::set<std::string> names;
  std::set<int> values;
  std::string joined;
  for (const auto& e : table) {
    CAPTURE(e.name);
    CHECK(names.insert(e.name).second);
    CHECK(values.insert(static_cast<int>(e.value)).second);
    CHECK(std::string(safeqp::EnumToString(table, e.value)) == e.name);
    CHECK(std::string(ToString(e.value)) == e.name);
    T back{};
    CHECK(safeqp::StringToEnum(table, e.name, &back));
    CHECK(back == e.value);
    joined += (joined.empty() ? "" : ",") + std::string(e.name);
  }
  // Enumerators are numbered 0..n-1 in the table's order.
  for (std::size_t k = 0; k < table.size(); ++k)
    CHECK(static_cast<int>(table[k].value) == static_cast<int>(k));
  T untouched = table.front().value;
  CHECK_FALSE(safeqp::StringToEnum(table, "no_such_name", &untouched));
  CHECK(untouched == table.front().value);
  CHECK_FALSE(safeqp::StringToEnum(table, std::string(table.front().name) + " ", &untouched));
  return joined;
}

}  // namespace

TEST_CASE("Run statuses have one name each, the words of outputs and journals", "[enum]") {
  CHECK(CheckTable(safeqp::RunStatusNames()) ==
        "completed,non_finite,interrupted,sink_error,bad_input");
  CHECK(std::string(ToString(static_cast<safeqp::RunStatus>(99))) == "unknown");
}

TEST_CASE("Scenario enums have one name table each, the scenario file's words", "[enum]") {
  CHECK(CheckTable(safeqp::MuFamilyNames()) == "inverse,exponential");
  CHECK(CheckTable(safeqp::AlphaFamilyNames()) == "linear,cubic");
  CHECK(CheckTable(safeqp::CommandTypeNames()) == "constant,tracking,goto_goal");
  CHECK(CheckTable(safeqp::CommandReferenceNames()) == "sinusoid,circle,waypoints");
  CHECK(CheckTable(safeqp::DeadlockRuleNames()) == "none,right_hand,perturb,keep_right");
  CHECK(CheckTable(safeqp::ActuationTypeNames()) == "ideal,linear,first_order,saturated_lag");
}

TEST_CASE("Filter, trace, culling and sweep enums have one name table each", "[enum]") {
  CHECK(CheckTable(safeqp::FilterTypeNames()) == "conventional,rp,rprf");
  CHECK(CheckTable(safeqp::FilterStatusNames()) == "ok,infeasible,braking,singular,solver_failure");
  CHECK(CheckTable(safeqp::BasisTypeNames()) == "polygon,fibonacci,explicit");
  CHECK(CheckTable(safeqp::BrakingReleaseNames()) == "latch,when_feasible");
  CHECK(CheckTable(safeqp::CullingModeNames()) == "exact,none");
  CHECK(CheckTable(safeqp::TraceFieldNames()) == "p,v,v_star,v_c,d,status,active,z,min_distance");
  CHECK(safeqp::TraceFieldNames().size() == static_cast<std::size_t>(safeqp::kNumTraceFields));
  CHECK(CheckTable(safeqp::RandomKindNames()) == "uniform,normal,log_uniform");
}

TEST_CASE("A model's kind is the name of its actuation type", "[enum]") {
  using T = safeqp::ActuationSpec::Type;
  Eigen::VectorXd tau(2), vmax(2), amax(2);
  tau << 0.2, 0.3;
  vmax << 1.0, 1.0;
  amax << 5.0, 5.0;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(2, 2);
  CHECK(std::string(safeqp::MakeIdealModel(2)->kind()) == "ideal");
  CHECK(std::string(safeqp::MakeLinearModel(-I, I, I)->kind()) == "linear");
  CHECK(std::string(safeqp::MakeFirstOrderModel(tau)->kind()) == "first_order");
  CHECK(std::string(safeqp::MakeSaturatedLagModel(tau, vmax, amax)->kind()) == "saturated_lag");
  CHECK(std::string(ToString(T::kSaturatedLag)) == "saturated_lag");
}

TEST_CASE("NamesFrom names a table by a ToString switch", "[enum]") {
  using safeqp::FilterType;
  const EnumNames<FilterType> t = safeqp::NamesFrom(
      {FilterType::kConventional, FilterType::kRp, FilterType::kRprf}, safeqp::ToString);
  CHECK(CheckTable(t) == "conventional,rp,rprf");
}

TEST_CASE("kNumFilterStatuses counts every FilterStatus and the metrics name each", "[enum]") {
  using safeqp::FilterStatus;
  std::set<std::string> names;
  for (int k = 0; k < safeqp::kNumFilterStatuses; ++k) {
    const std::string n = ToString(static_cast<FilterStatus>(k));
    CHECK(n != "unknown");
    names.insert(n);
  }
  CHECK(names.size() == static_cast<std::size_t>(safeqp::kNumFilterStatuses));
  // One past the last is not a status (a new status must be counted).
  CHECK(std::string(ToString(static_cast<FilterStatus>(safeqp::kNumFilterStatuses))) == "unknown");

  // VisitMetrics names the counts qp_status_<name>, in FilterStatus order.
  struct Names final : safeqp::MetricVisitor {
    std::string counts;
    void Scalar(const char*, double) override {}
    void Integer(const char* name, long value) override {
      const std::string n = name;
      if (n.rfind("qp_status_", 0) == 0) counts += n + "=" + std::to_string(value) + ";";
    }
    void Boolean(const char*, bool) override {}
    void Text(const char*, const std::string&) override {}
    void PerAgent(const char*, const std::vector<double>&) override {}
  } v;
  safeqp::RunSummary s;
  for (int k = 0; k < safeqp::kNumFilterStatuses; ++k) s.status_counts[k] = 10 + k;
  safeqp::VisitMetrics(s, &v);
  CHECK(v.counts ==
        "qp_status_ok=10;qp_status_infeasible=11;qp_status_braking=12;qp_status_singular=13;"
        "qp_status_solver_failure=14;");
}

#ifdef SAFEQP_WITH_IDENT
TEST_CASE("Fit statuses have one name each, the identification report's words", "[enum]") {
  CHECK(CheckTable(safeqp::ident::FitStatusNames()) == "converged,iteration limit,failed");
}

TEST_CASE("Identification and replay config enums have one name table each", "[enum]") {
  namespace id = safeqp::ident;
  CHECK(CheckTable(id::DetrendNames()) == "none,mean,linear");
  CHECK(CheckTable(id::DataFormatNames()) == "text,hdf5");
  CHECK(CheckTable(id::OutputKindNames()) == "velocity,position");
  CHECK(CheckTable(id::OnNanNames()) == "drop,error");
  CHECK(CheckTable(id::SplitByNames()) == "none,filter,record,time");
  CHECK(CheckTable(id::SelectionNames()) == "bic,aic,validation");
  CHECK(CheckTable(id::StructureNames()) == "coupled,diagonal");
  CHECK(CheckTable(id::DelimiterNames()) == "auto,whitespace,comma,semicolon,tab");
  CHECK(CheckTable(id::RateNames()) == "backward,forward,central");
  CHECK(CheckTable(id::InitialNames()) == "rest,steady");
  CHECK(CheckTable(id::ReplayModelKindNames()) == "paper,ideal,file");
}
#endif
