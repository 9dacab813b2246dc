// FormatNumber (core/problem.h), the number text of messages and reports:
// "%.*g" with the given significant digits, one text for the non-finite
// values; ProblemNumber is the stream's default text.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "safeqp/core/problem.h"

using safeqp::FormatNumber;

TEST_CASE("FormatNumber prints the significant digits %g prints", "[format]") {
  CHECK(FormatNumber(1.0 / 3.0, 6) == "0.333333");
  CHECK(FormatNumber(1.0 / 3.0, 4) == "0.3333");
  CHECK(FormatNumber(0.1, 17) == "0.10000000000000001");
  CHECK(FormatNumber(2.5e-7, 6) == "2.5e-07");
  CHECK(FormatNumber(123456789.0, 6) == "1.23457e+08");
  CHECK(FormatNumber(123456789.0, 10) == "123456789");
  CHECK(FormatNumber(-0.0, 6) == "-0");
  CHECK(FormatNumber(42.0, 17) == "42");
  // Digits are clamped to 1..17.
  CHECK(FormatNumber(123.0, 0) == "1e+02");
  CHECK(FormatNumber(0.1, 40) == "0.10000000000000001");
}

TEST_CASE("FormatNumber has one text for NaN and for each infinity", "[format]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int digits : {1, 6, 10, 17}) {
    CAPTURE(digits);
    CHECK(FormatNumber(nan, digits) == "nan");
    CHECK(FormatNumber(std::copysign(nan, -1.0), digits) == "nan");
    CHECK(FormatNumber(inf, digits) == "inf");
    CHECK(FormatNumber(-inf, digits) == "-inf");
  }
}

TEST_CASE("ProblemNumber is the stream's default text of a finite number", "[format]") {
  for (double v : {0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, 1e-5, 12345678.9, -2.5e300, 5e-324, 0.65}) {
    std::ostringstream os;
    os << v;
    CAPTURE(os.str());
    CHECK(safeqp::ProblemNumber(v) == os.str());
  }
}
