// io/h5_writer.h round trips: every dataset, attribute and stream kind is read
// back (io/h5_reader.h for the values, the HDF5 C API for the stored element
// types), the temporary name and the rename of Commit(), a writer destroyed
// without Commit() leaving no file and a previous file untouched, a failed
// call keeping the first error, and the same content giving the same bytes.
#include <hdf5.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/io/h5_reader.h"
#include "safeqp/io/h5_writer.h"

namespace {

using safeqp::H5Reader;
using safeqp::H5Writer;

// The stored element class and size of a dataset (C API, independent of H5Reader).
void StoredType(const std::string& file, const std::string& path, H5T_class_t* cls,
                std::size_t* size, H5T_sign_t* sign) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  REQUIRE(d >= 0);
  const hid_t t = H5Dget_type(d);
  *cls = H5Tget_class(t);
  *size = H5Tget_size(t);
  *sign = *cls == H5T_INTEGER ? H5Tget_sign(t) : H5T_SGN_ERROR;
  H5Tclose(t);
  H5Dclose(d);
  H5Fclose(f);
}

// Writes the same content to `path` and commits it.
bool WriteSample(const std::string& path) {
  H5Writer w(path);
  w.Group("/g");
  w.Group("/g/sub");
  const std::vector<double> dbl = {1.5, -2.25, 0.0, 1e-300, 3.0e10, -0.125};
  w.Write("/g/dbl", {2, 3}, dbl.data());
  const std::vector<std::int32_t> i32 = {-2147483647, 0, 7, 2147483647};
  w.Write("/g/i32", {4}, i32.data());
  const std::vector<std::int8_t> i8 = {-128, 0, 127};
  w.Write("/g/sub/i8", {3}, i8.data());
  const std::vector<std::uint8_t> u8 = {0, 1, 254, 255};
  w.Write("/u8", {2, 2}, u8.data());
  w.Write("/names", std::vector<std::string>{"rp", "rprf", "conventional"});
  const std::vector<std::uint8_t> flags = {1, 0, 0, 1, 1, 0};
  w.WriteBool("/flags", {3, 2}, flags.data());
  w.Attr("/", "number", 0.1);
  w.Attr("/", "count", static_cast<std::int64_t>(-9007199254740991LL));
  w.Attr("/g", "text", std::string("D = 0.6 m"));
  w.Attr("/g/dbl", "values", std::vector<double>{1.0, 2.5, -3.0});
  w.Attr("/g/i32", "ints", std::vector<std::int64_t>{-1, 0, 42});
  w.Attr("/g/sub", "list", std::vector<std::string>{"a", "bc", ""});
  const int s = w.OpenStream("/g/stream", H5Writer::Type::kDouble, {2}, {4, 2}, 4);
  REQUIRE(s >= 0);
  const std::vector<double> rows = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  w.AppendRows(s, 3, rows.data());
  w.AppendRows(s, 5, rows.data() + 6);
  const int s8 = w.OpenStream("/g/stream8", H5Writer::Type::kInt8, {}, {2}, 0);
  const std::vector<std::int8_t> st = {3, -4, 5};
  w.AppendRows(s8, 3, st.data());
  REQUIRE(w.ok());
  return w.Commit();
}

std::vector<double> Dataset(const H5Reader& r, const std::string& path,
                            std::vector<std::uint64_t>* dims) {
  std::vector<double> v;
  CHECK(r.ReadDataset(path, &v, dims));
  return v;
}

}  // namespace

TEST_CASE("H5Writer round trip: every dataset, attribute and stream reads back", "[h5]") {
  Sandbox box;
  const std::string path = (box.work() / "out.h5").string();
  REQUIRE(WriteSample(path));
  H5Reader r(path);
  REQUIRE(r.ok());
  CHECK(r.IsGroup("/g"));
  CHECK(r.IsGroup("/g/sub"));
  CHECK(r.Members("/g") == std::vector<std::string>{"dbl", "i32", "stream", "stream8", "sub"});
  std::vector<std::uint64_t> dims;
  CHECK(Dataset(r, "/g/dbl", &dims) ==
        std::vector<double>{1.5, -2.25, 0.0, 1e-300, 3.0e10, -0.125});
  CHECK(dims == std::vector<std::uint64_t>{2, 3});
  CHECK(Dataset(r, "/g/i32", &dims) == std::vector<double>{-2147483647, 0, 7, 2147483647});
  CHECK(Dataset(r, "/g/sub/i8", &dims) == std::vector<double>{-128, 0, 127});
  CHECK(Dataset(r, "/u8", &dims) == std::vector<double>{0, 1, 254, 255});
  CHECK(dims == std::vector<std::uint64_t>{2, 2});
  // Booleans (an HDF5 enum) read as 0 and 1.
  CHECK(Dataset(r, "/flags", &dims) == std::vector<double>{1, 0, 0, 1, 1, 0});
  CHECK(dims == std::vector<std::uint64_t>{3, 2});
  CHECK_FALSE(r.DatasetIsString("/flags"));
  std::vector<std::string> names;
  CHECK(r.DatasetIsString("/names"));
  CHECK(r.ReadDataset("/names", &names));
  CHECK(names == std::vector<std::string>{"rp", "rprf", "conventional"});
  // Streams: 3 + 5 rows of 2, then 3 scalars.
  CHECK(Dataset(r, "/g/stream", &dims) ==
        std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15});
  CHECK(dims == std::vector<std::uint64_t>{8, 2});
  CHECK(Dataset(r, "/g/stream8", &dims) == std::vector<double>{3, -4, 5});
  CHECK(dims == std::vector<std::uint64_t>{3});

  std::vector<double> num;
  CHECK(r.ReadAttr("/", "number", &num));
  CHECK(num == std::vector<double>{0.1});
  CHECK(r.ReadAttr("/", "count", &num));
  CHECK(num == std::vector<double>{-9007199254740991.0});
  CHECK(r.ReadAttr("/g/dbl", "values", &num));
  CHECK(num == std::vector<double>{1.0, 2.5, -3.0});
  CHECK(r.ReadAttr("/g/i32", "ints", &num));
  CHECK(num == std::vector<double>{-1, 0, 42});
  std::vector<std::string> text;
  CHECK(r.AttrIsString("/g", "text"));
  CHECK(r.ReadAttr("/g", "text", &text));
  CHECK(text == std::vector<std::string>{"D = 0.6 m"});
  CHECK(r.ReadAttr("/g/sub", "list", &text));
  CHECK(text == std::vector<std::string>{"a", "bc", ""});
  CHECK(r.AttrNames("/") == std::vector<std::string>{"count", "number"});

  // Element types as stored.
  H5T_class_t cls;
  std::size_t size;
  H5T_sign_t sign;
  StoredType(path, "/g/dbl", &cls, &size, &sign);
  CHECK((cls == H5T_FLOAT && size == 8));
  StoredType(path, "/g/i32", &cls, &size, &sign);
  CHECK((cls == H5T_INTEGER && size == 4 && sign == H5T_SGN_2));
  StoredType(path, "/g/sub/i8", &cls, &size, &sign);
  CHECK((cls == H5T_INTEGER && size == 1 && sign == H5T_SGN_2));
  StoredType(path, "/u8", &cls, &size, &sign);
  CHECK((cls == H5T_INTEGER && size == 1 && sign == H5T_SGN_NONE));
  StoredType(path, "/flags", &cls, &size, &sign);
  CHECK((cls == H5T_ENUM && size == 1));
  StoredType(path, "/g/stream8", &cls, &size, &sign);
  CHECK((cls == H5T_INTEGER && size == 1 && sign == H5T_SGN_2));
}

TEST_CASE("H5Writer writes under a temporary name and renames on Commit", "[h5]") {
  Sandbox box;
  const std::string path = (box.work() / "t.h5").string();
  {
    H5Writer w(path);
    REQUIRE(w.ok());
    CHECK(w.temporary_path() == path + ".tmp-" + std::to_string(getpid()));
    const double x = 1.0;
    w.Write("/x", {1}, &x);
    CHECK(fs::exists(w.temporary_path()));
    CHECK_FALSE(fs::exists(path));
    REQUIRE(w.Commit());
    CHECK_FALSE(fs::exists(w.temporary_path()));
    CHECK(fs::exists(path));
  }
  CHECK(box.Files() == std::set<std::string>{"t.h5"});
  // A second writer destroyed without Commit leaves the first file as it was.
  const std::string before = ReadText(path);
  {
    H5Writer w(path);
    const double y = 2.0;
    w.Write("/y", {1}, &y);
  }
  CHECK(box.Files() == std::set<std::string>{"t.h5"});
  CHECK(ReadText(path) == before);
  H5Reader r(path);
  CHECK(r.IsDataset("/x"));
  CHECK_FALSE(r.IsDataset("/y"));
}

TEST_CASE("H5Writer keeps the first error and commits nothing after one", "[h5]") {
  Sandbox box;
  const std::string path = (box.work() / "bad.h5").string();
  H5Writer w(path);
  REQUIRE(w.ok());
  w.Group("/missing/child");  // parent does not exist
  CHECK_FALSE(w.ok());
  const std::string first = w.error();
  CHECK_THAT(first, Catch::Matchers::Contains("/missing/child"));
  const double x = 1.0;
  w.Write("/x", {1}, &x);
  CHECK(w.error() == first);
  CHECK_FALSE(w.Commit());
  CHECK(box.Files().empty());
}

TEST_CASE("H5Writer: the same content gives the same bytes", "[h5]") {
  Sandbox box;
  const std::string a = (box.work() / "a.h5").string(), b = (box.work() / "b.h5").string();
  REQUIRE(WriteSample(a));
  REQUIRE(WriteSample(b));
  const std::string ta = ReadText(a), tb = ReadText(b);
  CHECK(ta.size() > 0);
  CHECK(ta == tb);
}
