// Texts in safeqp's HDF5 files (io/h5_writer.h, io/h5_reader.h): a single
// string is a variable-length UTF-8 string of any size, as an attribute or a
// scalar dataset, read back byte for byte; lists of strings stay fixed-length;
// booleans are h5py's enum. Commit's read-back verification covers them all.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "safeqp/io/h5_reader.h"
#include "safeqp/io/h5_writer.h"

namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& stem) {
  return (fs::temp_directory_path() / (stem + "_" + std::to_string(::getpid()) + ".h5")).string();
}

// A text of `bytes` bytes of YAML-like lines with multi-byte UTF-8 characters.
std::string LongText(std::size_t bytes) {
  std::mt19937 rng(7);
  std::string s;
  while (s.size() < bytes) {
    s += "  - {name: a" + std::to_string(rng() % 100000) + ", note: \"\xce\xbc \xe2\x89\xa5 D\"}\n";
  }
  return s;
}

}  // namespace

TEST_CASE("A text of any size round-trips as a variable-length UTF-8 string") {
  const std::string path = TempPath("h5_text");
  for (std::size_t bytes :
       {std::size_t{0}, std::size_t{100}, std::size_t{70000}, std::size_t{3} << 20}) {
    const std::string text = LongText(bytes);
    {
      safeqp::H5Writer w(path);
      w.Attr("/", "scenario", text);
      w.WriteText("/journal", text);
      w.Units("/journal", "");
      w.Attr("/", "names", std::vector<std::string>{"q1", "obstacle \xce\xb1"});
      const std::vector<std::uint8_t> flags = {0, 1, 1};
      w.WriteBool("/flags", {3}, flags.data());
      REQUIRE(w.Commit());
    }
    safeqp::H5Reader r(path);
    REQUIRE(r.ok());
    std::vector<std::string> got;
    REQUIRE(r.AttrIsString("/", "scenario"));
    REQUIRE(r.ReadAttr("/", "scenario", &got));
    REQUIRE(got.size() == 1);
    CHECK(got[0] == text);
    REQUIRE(r.ReadDataset("/journal", &got));
    REQUIRE(got.size() == 1);
    CHECK(got[0] == text);
    REQUIRE(r.ReadAttr("/journal", "units", &got));
    CHECK(got == std::vector<std::string>{""});
    REQUIRE(r.ReadAttr("/", "names", &got));
    CHECK(got == std::vector<std::string>{"q1", "obstacle \xce\xb1"});
    CHECK(r.IsDataset("/flags"));
  }
  fs::remove(path);
}
