#include "safeqp/io/h5_reader.h"

#include <hdf5.h>

#include <algorithm>
#include <fstream>

namespace safeqp {

namespace {

/// Fixed-length strings of `width` bytes each from `buf`, cut at the first NUL.
std::vector<std::string> SplitFixed(const std::vector<char>& buf, std::size_t width,
                                    std::size_t n) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) {
    std::string s(&buf[i * width], width);
    out.push_back(s.substr(0, s.find('\0')));
  }
  return out;
}

/// Variable-length strings (n of them) of an attribute (`attr` >= 0) or a dataset.
bool ReadVlen(hid_t set, hid_t attr, std::size_t n, std::vector<std::string>* out) {
  const hid_t mem = H5Tcopy(H5T_C_S1);
  if (mem < 0) return false;
  H5Tset_size(mem, H5T_VARIABLE);
  H5Tset_cset(mem, H5T_CSET_UTF8);
  std::vector<char*> chars(n, nullptr);
  const bool good =
      n == 0 || (attr >= 0 ? H5Aread(attr, mem, chars.data())
                           : H5Dread(set, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, chars.data())) >= 0;
  out->clear();
  for (char* c : chars) {
    if (good) out->push_back(c != nullptr ? c : "");
    if (c != nullptr) H5free_memory(c);
  }
  H5Tclose(mem);
  return good;
}

// Enums read as their integer values (HDF5 converts them): the booleans of
// h5_writer.h (h5py's numpy bool, FALSE = 0, TRUE = 1) read as 0 and 1.
bool IsNumericClass(H5T_class_t c) { return c == H5T_INTEGER || c == H5T_FLOAT || c == H5T_ENUM; }

herr_t CollectName(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

herr_t CollectAttr(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

H5O_type_t ObjectType(hid_t file, const std::string& path) {
  if (path != "/" && H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) return H5O_TYPE_UNKNOWN;
  H5O_info_t info;
  if (H5Oget_info_by_name2(file, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
    return H5O_TYPE_UNKNOWN;
  }
  return info.type;
}

}  // namespace

H5Reader::H5Reader(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::ifstream(path)) {
    error_ = path + ": cannot read";
    return;
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    error_ = path + ": not an HDF5 file";
    return;
  }
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) error_ = path + ": HDF5 cannot open it";
}

H5Reader::~H5Reader() {
  if (file_ >= 0) H5Fclose(file_);
}

bool H5Reader::IsGroup(const std::string& path) const {
  return ok() && ObjectType(file_, path) == H5O_TYPE_GROUP;
}

bool H5Reader::IsDataset(const std::string& path) const {
  return ok() && ObjectType(file_, path) == H5O_TYPE_DATASET;
}

std::vector<std::string> H5Reader::Members(const std::string& path) const {
  std::vector<std::string> names;
  if (!IsGroup(path)) return names;
  H5Literate_by_name(file_, path.c_str(), H5_INDEX_NAME, H5_ITER_INC, nullptr, CollectName, &names,
                     H5P_DEFAULT);
  return names;
}

std::vector<std::string> H5Reader::AttrNames(const std::string& path) const {
  std::vector<std::string> names;
  if (!ok() || ObjectType(file_, path) == H5O_TYPE_UNKNOWN) return names;
  H5Aiterate_by_name(file_, path.c_str(), H5_INDEX_NAME, H5_ITER_INC, nullptr, CollectAttr, &names,
                     H5P_DEFAULT);
  return names;
}

bool H5Reader::AttrIsString(const std::string& path, const std::string& name) const {
  if (!ok() || H5Aexists_by_name(file_, path.c_str(), name.c_str(), H5P_DEFAULT) <= 0) {
    return false;
  }
  const hid_t a = H5Aopen_by_name(file_, path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  const bool s = H5Tget_class(type) == H5T_STRING;
  H5Tclose(type);
  H5Aclose(a);
  return s;
}

bool H5Reader::ReadAttr(const std::string& path, const std::string& name,
                        std::vector<double>* out) const {
  if (!ok() || H5Aexists_by_name(file_, path.c_str(), name.c_str(), H5P_DEFAULT) <= 0) {
    return false;
  }
  const hid_t a = H5Aopen_by_name(file_, path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  const hid_t space = H5Aget_space(a);
  const hssize_t n = std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 0);
  bool good = IsNumericClass(H5Tget_class(type));
  if (good) {
    out->assign(static_cast<std::size_t>(n), 0.0);
    good = n == 0 || H5Aread(a, H5T_NATIVE_DOUBLE, out->data()) >= 0;
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return good;
}

bool H5Reader::ReadAttr(const std::string& path, const std::string& name,
                        std::vector<std::string>* out) const {
  if (!ok() || H5Aexists_by_name(file_, path.c_str(), name.c_str(), H5P_DEFAULT) <= 0) {
    return false;
  }
  const hid_t a = H5Aopen_by_name(file_, path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  const hid_t space = H5Aget_space(a);
  const hssize_t n = std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 0);
  bool good = H5Tget_class(type) == H5T_STRING;
  if (good && H5Tis_variable_str(type) > 0) {
    good = ReadVlen(-1, a, static_cast<std::size_t>(n), out);
  } else if (good) {
    const std::size_t width = H5Tget_size(type);
    std::vector<char> buf(width * static_cast<std::size_t>(n) + 1, '\0');
    good = n == 0 || H5Aread(a, type, buf.data()) >= 0;
    if (good) *out = SplitFixed(buf, width, static_cast<std::size_t>(n));
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return good;
}

bool H5Reader::DatasetIsString(const std::string& path) const {
  if (!IsDataset(path)) return false;
  const hid_t set = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  const hid_t type = H5Dget_type(set);
  const bool s = H5Tget_class(type) == H5T_STRING;
  H5Tclose(type);
  H5Dclose(set);
  return s;
}

bool H5Reader::ReadDataset(const std::string& path, std::vector<double>* out,
                           std::vector<std::uint64_t>* dims) const {
  if (!IsDataset(path)) return false;
  const hid_t set = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  const hid_t type = H5Dget_type(set);
  const hid_t space = H5Dget_space(set);
  const int rank = std::max(H5Sget_simple_extent_ndims(space), 0);
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, d.data(), nullptr);
  dims->assign(d.begin(), d.end());
  const hssize_t n = std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 0);
  bool good = IsNumericClass(H5Tget_class(type));
  if (good) {
    out->assign(static_cast<std::size_t>(n), 0.0);
    good =
        n == 0 || H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out->data()) >= 0;
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(set);
  return good;
}

bool H5Reader::ReadDataset(const std::string& path, std::vector<std::string>* out) const {
  if (!IsDataset(path)) return false;
  const hid_t set = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  const hid_t type = H5Dget_type(set);
  const hid_t space = H5Dget_space(set);
  const hssize_t n = std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 0);
  bool good = H5Tget_class(type) == H5T_STRING;
  if (good && H5Tis_variable_str(type) > 0) {
    good = ReadVlen(set, -1, static_cast<std::size_t>(n), out);
  } else if (good) {
    const std::size_t width = H5Tget_size(type);
    std::vector<char> buf(width * static_cast<std::size_t>(n) + 1, '\0');
    good = n == 0 || H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0;
    if (good) *out = SplitFixed(buf, width, static_cast<std::size_t>(n));
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(set);
  return good;
}

}  // namespace safeqp
