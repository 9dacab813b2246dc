// The one JSON path (io/json.h): number texts against their closed forms and
// against strtod and nlohmann-json's reader, layouts against literal texts,
// parse errors located; the sweep journal (io/results_table.h) read back,
// including a journal text as earlier versions wrote it.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "safeqp/io/json.h"
#include "safeqp/io/results_table.h"

namespace safeqp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST_CASE("NumberText writes integers as integers and the rest as the shortest round trip",
          "[json]") {
  CHECK(NumberText(3) == "3");
  CHECK(NumberText(-2) == "-2");
  CHECK(NumberText(0.0) == "0");
  CHECK(NumberText(-0.0) == "0");
  CHECK(NumberText(1000) == "1000");
  CHECK(NumberText(999999999999999.0) == "999999999999999");
  CHECK(NumberText(1e15) == "1e+15");
  CHECK(NumberText(2.5e20) == "2.5e+20");
  CHECK(NumberText(0.1) == "0.1");
  CHECK(NumberText(-0.25) == "-0.25");
  CHECK(NumberText(0.0005) == "0.0005");
  CHECK(NumberText(1e-5) == "1e-05");
  CHECK(NumberText(123456.5) == "123456.5");
  CHECK(NumberText(1.0 / 3.0) == "0.3333333333333333");
  CHECK(NumberText(0.1 + 0.2) == "0.30000000000000004");
  CHECK(NumberText(std::numeric_limits<double>::max()) == "1.7976931348623157e+308");
  CHECK(NumberText(std::numeric_limits<double>::denorm_min()) == "5e-324");
  CHECK(NumberText(kNaN) == "null");
  CHECK(NumberText(kInf) == "null");
  CHECK(NumberText(-kInf) == "null");
}

TEST_CASE("NumberText reads back to the same double, through strtod and through the JSON reader",
          "[json]") {
  std::mt19937_64 rng(12);
  std::uniform_int_distribution<int> exponent(-30, 30);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  for (int k = 0; k < 20000; ++k) {
    double v = 0;
    if (k % 2 == 0) {
      v = std::ldexp(mantissa(rng), exponent(rng));
    } else {  // Any bit pattern that is a finite double.
      const std::uint64_t bits = rng();
      std::memcpy(&v, &bits, sizeof v);
      if (!std::isfinite(v)) continue;
    }
    const std::string t = NumberText(v);
    INFO(t);
    REQUIRE(std::strtod(t.c_str(), nullptr) == v + 0.0);
    const std::optional<Json> j = ParseJson(t);
    REQUIRE(j);
    REQUIRE(j->is_number());
    CHECK(j->get<double>() == v + 0.0);
    // At most 17 significant digits, the most a double needs.
    std::string digits;
    for (const char c : t.substr(0, t.find('e'))) {
      if (c >= '0' && c <= '9' && (c != '0' || !digits.empty())) digits += c;
    }
    CHECK(digits.size() <= 17);
  }
}

TEST_CASE("DumpJson keeps member order and writes the project's number texts", "[json]") {
  Json j;
  j["z"] = "a\"b\\c\nd\t\x01";
  j["i"] = 3;
  j["f"] = 2.0;
  j["x"] = 0.1;
  j["nan"] = kNaN;
  j["inf"] = -kInf;
  j["b"] = true;
  j["n"] = nullptr;
  j["a"] = Json::array({1, 2.5, Json::array()});
  j["o"] = Json::object();
  j["u"] = std::uint64_t{18446744073709551615ULL};
  CHECK(DumpJson(j) ==
        "{\"z\":\"a\\\"b\\\\c\\nd\\t\\u0001\",\"i\":3,\"f\":2,\"x\":0.1,\"nan\":null,"
        "\"inf\":null,\"b\":true,\"n\":null,\"a\":[1,2.5,[]],\"o\":{},"
        "\"u\":18446744073709551615}");
  CHECK(DumpJson(Json::array({1.5, "s", Json::object({{"k", -1e-7}})}), JsonLayout::kSpaced) ==
        "[1.5, \"s\", {\"k\": -1e-07}]");
  // UTF-8 is kept; an invalid byte becomes U+FFFD.
  CHECK(DumpJson(Json("\xc3\xa9t\xc3\xa9")) == "\"\xc3\xa9t\xc3\xa9\"");
  CHECK(DumpJson(Json("a\xff"
                      "b")) ==
        "\"a\xef\xbf\xbd"
        "b\"");
}

TEST_CASE("JsonLayout::kLines puts top-level members and arrays of objects on lines", "[json]") {
  Json j;
  j["suite"] = 2;
  j["machine"] = {{"cores", 2}, {"load", {0.5, 1.0}}};
  j["benchmarks"] = Json::array({Json{{"name", "a"}, {"samples", {1.5, 2.0}}},
                                 Json{{"name", "b"}, {"samples", Json::array()}}});
  j["notes"] = {"x", "y"};
  j["empty"] = Json::array();
  CHECK(DumpJson(j, JsonLayout::kLines) ==
        "{\n"
        "  \"suite\": 2,\n"
        "  \"machine\": {\"cores\": 2, \"load\": [0.5, 1]},\n"
        "  \"benchmarks\": [\n"
        "    {\"name\": \"a\", \"samples\": [1.5, 2]},\n"
        "    {\"name\": \"b\", \"samples\": []}\n"
        "  ],\n"
        "  \"notes\": [\"x\", \"y\"],\n"
        "  \"empty\": []\n"
        "}");
}

TEST_CASE("ParseJson reads JSON back and locates what is not JSON", "[json]") {
  const std::string text =
      "{\"a\":[1,2.5,null,true],\"b\":{\"c\":\"d\\u00e9\"},\"big\":18446744073709551615}";
  const std::optional<Json> j = ParseJson(text);
  REQUIRE(j);
  CHECK(DumpJson(*j) ==
        "{\"a\":[1,2.5,null,true],\"b\":{\"c\":\"d\xc3\xa9\"},\"big\":18446744073709551615}");
  CHECK(std::isnan(JsonDouble(j->at("a").at(2))));
  CHECK(JsonDouble(j->at("a").at(1)) == 2.5);
  CHECK_THROWS(JsonDouble(j->at("b")));

  std::string error;
  CHECK_FALSE(ParseJson("{\"a\": 1,\n  \"b\": }", &error));
  CHECK_THAT(error, Catch::Matchers::StartsWith("line 2, column "));
  for (const char* bad : {"", "{\"run\":3,\"point\":1,\"fil", "{a: 1}", "[1,]", "nan", "{} x",
                          "\xff\xfe", "\"\\ud800\"", "01"}) {
    error.clear();
    CHECK_FALSE(ParseJson(bad, &error));
    CHECK_FALSE(error.empty());
  }
}

// A journal as the writer of earlier versions (hand-written JSON) wrote it.
const char* const kOldJournal =
    "{\"safeqp_sweep\":1,\"fingerprint\":\"0123456789abcdef\",\"shard\":\"2/3\",\"runs\":4,"
    "\"filters\":[\"rp\",\"rprf\"],\"parameters\":[\"safety.D\"],\"sweep_text\":\"base: "
    "b.yaml\\naxes:\\n  - {path: safety.D, values: [0.2, 0.3]}\\n\",\"base_text\":\"name: "
    "\\\"b\\\"\\n\",\"base_sets\":[\"simulation.duration=1\"]}\n"
    "{\"run\":1,\"point\":0,\"filter\":1,\"seed\":2147483647,\"params\":[\"0.2\"],"
    "\"status\":\"completed\",\"message\":\"\",\"numbers\":{\"collision\":0,\"min_distance\":"
    "0.38262117490360925,\"steps\":1000,\"deadlock_time\":null},\"texts\":{\"where\":\"a\\tb\"},"
    "\"arrays\":{\"final_distance_to_goal\":[0.0005,null,3]}}\n";

TEST_CASE("ParseJournal reads journals of earlier versions and what RecordLine writes",
          "[json][sweep]") {
  SweepHeader h;
  std::vector<RunRecord> recs;
  std::size_t good = 0;
  std::string error;
  REQUIRE(ParseJournal(kOldJournal, &h, &recs, &good, &error));
  CHECK(good == std::strlen(kOldJournal));
  CHECK(h.fingerprint == "0123456789abcdef");
  CHECK(h.shard_k == 2);
  CHECK(h.shard_n == 3);
  CHECK(h.runs_total == 4);
  CHECK(h.filters == std::vector<std::string>{"rp", "rprf"});
  CHECK(h.parameters == std::vector<std::string>{"safety.D"});
  CHECK(h.sweep_text == "base: b.yaml\naxes:\n  - {path: safety.D, values: [0.2, 0.3]}\n");
  CHECK(h.base_text == "name: \"b\"\n");
  CHECK(h.base_sets == std::vector<std::string>{"simulation.duration=1"});
  REQUIRE(recs.size() == 1);
  const RunRecord& r = recs[0];
  CHECK(r.run == 1);
  CHECK(r.point == 0);
  CHECK(r.filter == 1);
  CHECK(r.seed == 2147483647u);
  CHECK(r.params == std::vector<std::string>{"0.2"});
  CHECK(r.status == RunStatus::kCompleted);
  REQUIRE(r.numbers.size() == 4);
  CHECK(r.numbers[1].first == "min_distance");
  CHECK(r.numbers[1].second == 0.38262117490360925);
  CHECK(r.numbers[2].second == 1000);
  CHECK(std::isnan(r.numbers[3].second));
  REQUIRE(r.texts.size() == 1);
  CHECK(r.texts[0].second == "a\tb");
  REQUIRE(r.arrays.size() == 1);
  REQUIRE(r.arrays[0].second.size() == 3);
  CHECK(r.arrays[0].second[0] == 0.0005);
  CHECK(std::isnan(r.arrays[0].second[1]));

  // Written again, the same text: the format did not change.
  std::string again = HeaderLine(h) + "\n";
  for (const RunRecord& x : recs) again += RecordLine(x) + "\n";
  CHECK(again == kOldJournal);
}

TEST_CASE("ParseJournal stops at a torn, damaged or incomplete line", "[json][sweep]") {
  const std::string head = kOldJournal;
  SweepHeader h;
  std::vector<RunRecord> recs;
  std::size_t good = 0;
  std::string error;
  const std::string record =
      head.substr(head.find("\n") + 1, head.size() - head.find("\n") - 2);  // Without '\n'.
  // A torn last line (no newline): ignored.
  REQUIRE(ParseJournal(head + record.substr(0, 40), &h, &recs, &good, &error));
  CHECK(recs.size() == 1);
  CHECK(good == head.size());
  // Damaged, not an object, or lacking a field: the parse ends before that line.
  for (const std::string& bad :
       {record.substr(0, 40), std::string("[1,2]"), std::string("null"),
        record.substr(0, record.find(",\"seed\"")) + record.substr(record.find(",\"params\"")),
        std::string("{\"run\":\"x\"}")}) {
    INFO(bad);
    REQUIRE(ParseJournal(head + bad + "\n" + record + "\n", &h, &recs, &good, &error));
    CHECK(recs.size() == 1);
    CHECK(good == head.size());
  }
  // No header line.
  CHECK_FALSE(ParseJournal(record + "\n", &h, &recs, &good, &error));
  CHECK(error == "not a safeqp sweep journal (no header line)");
  CHECK_FALSE(ParseJournal("{\"safeqp_sweep\":1,\"fing", &h, &recs, &good, &error));
  CHECK_FALSE(ParseJournal("garbage\n", &h, &recs, &good, &error));
}

}  // namespace
}  // namespace safeqp
