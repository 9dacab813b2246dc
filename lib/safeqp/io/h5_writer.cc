#include "safeqp/io/h5_writer.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace safeqp {

H5Writer::H5Writer(const std::string& path)
    : path_(path), tmp_path_(path + ".tmp-" + std::to_string(::getpid())) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18);
  file_ = H5Fcreate(tmp_path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (file_ < 0) Fail("cannot create " + tmp_path_ + " (" + std::strerror(errno) + ")");
}

H5Writer::~H5Writer() {
  CloseStreams();
  if (file_ >= 0) H5Fclose(file_);
  if (!committed_) std::remove(tmp_path_.c_str());
}

void H5Writer::Fail(const std::string& what) {
  if (error_.empty()) error_ = path_ + ": " + what;
}

void H5Writer::Group(const std::string& path) {
  if (!ok()) return;
  const hid_t g = H5Gcreate2(file_, path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) {
    Fail("cannot create group " + path);
    return;
  }
  H5Gclose(g);
}

void H5Writer::WriteRaw(const std::string& path, const std::vector<std::uint64_t>& dims, long type,
                        const void* data) {
  if (!ok()) return;
  std::vector<hsize_t> d(dims.begin(), dims.end());
  const hid_t space = H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr);
  const hid_t set = H5Dcreate2(file_, path.c_str(), static_cast<hid_t>(type), space, H5P_DEFAULT,
                               H5P_DEFAULT, H5P_DEFAULT);
  hsize_t count = 1;
  for (hsize_t x : d) count *= x;
  if (set < 0 || (count > 0 && H5Dwrite(set, static_cast<hid_t>(type), H5S_ALL, H5S_ALL,
                                        H5P_DEFAULT, data) < 0)) {
    Fail("cannot write dataset " + path);
  }
  if (set >= 0) H5Dclose(set);
  H5Sclose(space);
}

void H5Writer::Write(const std::string& path, const std::vector<std::uint64_t>& dims,
                     const double* data) {
  WriteRaw(path, dims, H5T_NATIVE_DOUBLE, data);
}
void H5Writer::Write(const std::string& path, const std::vector<std::uint64_t>& dims,
                     const std::int32_t* data) {
  WriteRaw(path, dims, H5T_NATIVE_INT32, data);
}
void H5Writer::Write(const std::string& path, const std::vector<std::uint64_t>& dims,
                     const std::int8_t* data) {
  WriteRaw(path, dims, H5T_NATIVE_INT8, data);
}
void H5Writer::Write(const std::string& path, const std::vector<std::uint64_t>& dims,
                     const std::uint8_t* data) {
  WriteRaw(path, dims, H5T_NATIVE_UINT8, data);
}

void H5Writer::Write(const std::string& path, const std::vector<std::string>& data) {
  if (!ok()) return;
  size_t width = 1;
  for (const std::string& v : data) width = std::max(width, v.size());
  std::vector<char> buf(width * data.size(), '\0');
  for (size_t i = 0; i < data.size(); ++i)
    std::memcpy(&buf[i * width], data[i].data(), data[i].size());
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, width);
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  H5Tset_cset(type, H5T_CSET_UTF8);
  WriteRaw(path, {data.size()}, type, buf.data());
  H5Tclose(type);
}

void H5Writer::AttrRaw(const std::string& object, const std::string& name, long type,
                       const std::vector<std::uint64_t>& dims, const void* data) {
  if (!ok()) return;
  std::vector<hsize_t> d(dims.begin(), dims.end());
  bool empty = false;
  for (hsize_t x : d) empty = empty || x == 0;
  // An empty list is stored with a null dataspace (h5py reads it as an empty array).
  const hid_t space = empty       ? H5Screate(H5S_NULL)
                      : d.empty() ? H5Screate(H5S_SCALAR)
                                  : H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr);
  const hid_t attr =
      H5Acreate_by_name(file_, object.c_str(), name.c_str(), static_cast<hid_t>(type), space,
                        H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (attr < 0 || (!empty && H5Awrite(attr, static_cast<hid_t>(type), data) < 0)) {
    Fail("cannot write attribute " + object + "@" + name);
  }
  if (attr >= 0) H5Aclose(attr);
  H5Sclose(space);
}

void H5Writer::Attr(const std::string& object, const std::string& name, double value) {
  AttrRaw(object, name, H5T_NATIVE_DOUBLE, {}, &value);
}

void H5Writer::Attr(const std::string& object, const std::string& name, std::int64_t value) {
  AttrRaw(object, name, H5T_NATIVE_INT64, {}, &value);
}

void H5Writer::Attr(const std::string& object, const std::string& name,
                    const std::vector<double>& value) {
  AttrRaw(object, name, H5T_NATIVE_DOUBLE, {value.size()}, value.data());
}

void H5Writer::Attr(const std::string& object, const std::string& name,
                    const std::vector<std::int64_t>& value) {
  AttrRaw(object, name, H5T_NATIVE_INT64, {value.size()}, value.data());
}

void H5Writer::Attr(const std::string& object, const std::string& name, const std::string& value) {
  if (!ok()) return;
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.empty() ? 1 : value.size());
  H5Tset_cset(type, H5T_CSET_UTF8);
  AttrRaw(object, name, type, {}, value.empty() ? "" : value.data());
  H5Tclose(type);
}

void H5Writer::Attr(const std::string& object, const std::string& name,
                    const std::vector<std::string>& value) {
  if (!ok()) return;
  size_t width = 1;
  for (const std::string& v : value) width = std::max(width, v.size());
  std::vector<char> buf(width * value.size(), '\0');
  for (size_t i = 0; i < value.size(); ++i)
    std::memcpy(&buf[i * width], value[i].data(), value[i].size());
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, width);
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  H5Tset_cset(type, H5T_CSET_UTF8);
  AttrRaw(object, name, type, {value.size()}, buf.data());
  H5Tclose(type);
}

namespace {
hid_t NativeType(H5Writer::Type t) {
  switch (t) {
    case H5Writer::Type::kDouble:
      return H5T_NATIVE_DOUBLE;
    case H5Writer::Type::kInt8:
      return H5T_NATIVE_INT8;
    case H5Writer::Type::kInt32:
      return H5T_NATIVE_INT32;
    case H5Writer::Type::kUInt8:
      return H5T_NATIVE_UINT8;
  }
  return H5T_NATIVE_DOUBLE;
}
}  // namespace

int H5Writer::OpenStream(const std::string& path, Type type,
                         const std::vector<std::uint64_t>& inner,
                         const std::vector<std::uint64_t>& chunk, int deflate_level) {
  if (!ok()) return -1;
  if (chunk.size() != inner.size() + 1 || deflate_level < 0 || deflate_level > 9) {
    Fail("bad stream layout for " + path);
    return -1;
  }
  std::vector<hsize_t> dims = {0}, maxdims = {H5S_UNLIMITED}, cdims;
  for (std::uint64_t d : inner) {
    dims.push_back(d);
    maxdims.push_back(d);
  }
  for (std::uint64_t c : chunk) cdims.push_back(std::max<hsize_t>(c, 1));
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(plist, static_cast<int>(cdims.size()), cdims.data());
  if (deflate_level > 0) {
    // Shuffle groups the bytes of each significance together, which is what
    // makes deflate effective on doubles and small integers.
    H5Pset_shuffle(plist);
    H5Pset_deflate(plist, static_cast<unsigned>(deflate_level));
  }
  const hid_t set =
      H5Dcreate2(file_, path.c_str(), NativeType(type), space, H5P_DEFAULT, plist, H5P_DEFAULT);
  H5Pclose(plist);
  H5Sclose(space);
  if (set < 0) {
    Fail("cannot create dataset " + path);
    return -1;
  }
  streams_.push_back({set, NativeType(type), std::vector<std::uint64_t>(dims.begin(), dims.end())});
  return static_cast<int>(streams_.size()) - 1;
}

void H5Writer::AppendRows(int stream, std::uint64_t rows, const void* data) {
  if (!ok() || stream < 0 || stream >= static_cast<int>(streams_.size()) || rows == 0) return;
  Stream& s = streams_[stream];
  std::vector<hsize_t> newdims(s.dims.begin(), s.dims.end());
  std::vector<hsize_t> start(newdims.size(), 0), count(newdims.begin(), newdims.end());
  start[0] = newdims[0];
  count[0] = rows;
  newdims[0] += rows;
  if (H5Dset_extent(s.id, newdims.data()) < 0) {
    Fail("cannot extend a trace dataset");
    return;
  }
  const hid_t fspace = H5Dget_space(s.id);
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hid_t mspace = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
  if (H5Dwrite(s.id, s.type, mspace, fspace, H5P_DEFAULT, data) < 0)
    Fail("cannot write a trace dataset");
  H5Sclose(mspace);
  H5Sclose(fspace);
  s.dims[0] = newdims[0];
}

void H5Writer::CloseStreams() {
  for (Stream& s : streams_) {
    if (s.id >= 0) H5Dclose(s.id);
    s.id = -1;
  }
}

bool H5Writer::Commit() {
  CloseStreams();
  if (!ok()) return false;
  if (H5Fclose(file_) < 0) {
    file_ = -1;
    Fail("cannot close " + tmp_path_);
    return false;
  }
  file_ = -1;
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    Fail(std::string("cannot rename temporary file (") + std::strerror(errno) + ")");
    return false;
  }
  committed_ = true;
  return true;
}

}  // namespace safeqp
