#include "safeqp/io/h5_writer.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>

namespace safeqp {

namespace {

// Temporary files of live writers, for the signal handler of
// InstallTemporaryCleanup (async-signal-safe: fixed storage, atomics).
constexpr int kSlots = 16;
constexpr std::size_t kSlotBytes = 4096;
char g_slot_path[kSlots][kSlotBytes];
// 0 free, 1 being filled, 2 holding a path the handler removes.
std::atomic<int> g_slot_state[kSlots];

int Register(const std::string& path) {
  if (path.size() >= kSlotBytes) return -1;
  for (int k = 0; k < kSlots; ++k) {
    int expected = 0;
    if (!g_slot_state[k].compare_exchange_strong(expected, 1)) continue;
    std::memcpy(g_slot_path[k], path.c_str(), path.size() + 1);
    g_slot_state[k].store(2);
    return k;
  }
  return -1;
}

void Unregister(int slot) {
  if (slot >= 0) g_slot_state[slot].store(0);
}

extern "C" void RemoveTemporariesAndDie(int sig) {
  for (int k = 0; k < kSlots; ++k) {
    if (g_slot_state[k].load() == 2) ::unlink(g_slot_path[k]);
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

std::uint64_t Fnv1a64(const void* data, std::uint64_t bytes, std::uint64_t h) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::uint64_t i = 0; i < bytes; ++i) {
    h ^= b[i];
    h *= 1099511628211ULL;
  }
  return h;
}
constexpr std::uint64_t kFnvBasis = 14695981039346656037ULL;

// Collects the descriptions of HDF5's error stack, innermost last.
herr_t CollectError(unsigned, const H5E_error2_t* e, void* out) {
  if (e->desc != nullptr) static_cast<std::vector<std::string>*>(out)->push_back(e->desc);
  return 0;
}

// The reason of HDF5's last failure: the system's message when a file
// operation failed ("No space left on device"), else HDF5's innermost
// description.
std::string Hdf5Reason(int saved_errno) {
  std::vector<std::string> descs;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, CollectError, &descs);
  H5Eclear2(H5E_DEFAULT);
  for (const std::string& d : descs) {
    const std::string key = "error message = '";
    const std::size_t at = d.find(key);
    if (at == std::string::npos) continue;
    const std::size_t end = d.find('\'', at + key.size());
    return d.substr(at + key.size(),
                    end == std::string::npos ? std::string::npos : end - at - key.size());
  }
  if (saved_errno != 0) return std::strerror(saved_errno);
  return descs.empty() ? "HDF5 error" : descs.back();
}

}  // namespace

int RegisterRemoveOnSignal(const std::string& path) { return Register(path); }
void UnregisterRemoveOnSignal(int slot) { Unregister(slot); }

void InstallTemporaryCleanup() {
  // HDF5's exit-time cleanup closes every id still open, and crashes on a file
  // whose close failed (a full disk): each writer closes its own objects, so
  // the cleanup has nothing else to do. Only effective before any other HDF5 call.
  H5dont_atexit();
  std::signal(SIGINT, RemoveTemporariesAndDie);
  std::signal(SIGTERM, RemoveTemporariesAndDie);
}

H5Writer::H5Writer(const std::string& path)
    : path_(path), tmp_path_(path + ".tmp-" + std::to_string(::getpid())) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  slot_ = Register(tmp_path_);
  errno = 0;
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (!Check(fapl, "cannot create a file access list")) return;
  const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  if (Check(fcpl, "cannot create a file creation list") &&
      Check(H5Pset_obj_track_times(fcpl, false), "cannot set the root group's times") &&
      Check(H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18), "cannot set the format")) {
    errno = 0;
    file_ = H5Fcreate(tmp_path_.c_str(), H5F_ACC_TRUNC, fcpl, fapl);
    if (file_ < 0) {
      const int e = errno;
      H5Eclear2(H5E_DEFAULT);
      Fail("cannot create " + tmp_path_ + " (" + std::strerror(e != 0 ? e : EIO) + ")");
    }
  }
  if (fcpl >= 0) H5Pclose(fcpl);
  H5Pclose(fapl);
}

H5Writer::~H5Writer() {
  if (!committed_) {
    Abandon();
    std::remove(tmp_path_.c_str());
  }
  Unregister(slot_);
}

void H5Writer::Fail(const std::string& what) {
  if (error_.empty()) error_ = path_ + ": " + what;
}

bool H5Writer::Check(long status, const std::string& what) {
  if (status >= 0) return true;
  const int e = errno;
  Fail(what + " (" + Hdf5Reason(e) + ")");
  return false;
}

void H5Writer::Remember(const std::string& object, const void* data, std::uint64_t bytes,
                        bool text) {
  written_.push_back({object, Fnv1a64(data, bytes, kFnvBasis), bytes, text});
}

void H5Writer::Abandon() {
  for (Stream& s : streams_) {
    if (s.id >= 0) H5Dclose(s.id);
    s.id = -1;
  }
  // Closed at most once: after a failed H5Fclose (a full disk) HDF5 keeps the
  // id but has freed part of the file's state, so a second close (or the
  // library's own exit-time cleanup, which InstallTemporaryCleanup turns off)
  // would crash.
  if (file_ >= 0) H5Fclose(file_);
  file_ = -1;
  H5Eclear2(H5E_DEFAULT);
}

void H5Writer::Group(const std::string& path) {
  if (!ok()) return;
  errno = 0;
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  if (!Check(gcpl, "cannot create group " + path) ||
      !Check(H5Pset_obj_track_times(gcpl, false), "cannot create group " + path)) {
    if (gcpl >= 0) H5Pclose(gcpl);
    return;
  }
  const hid_t g = H5Gcreate2(file_, path.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (!Check(g, "cannot create group " + path)) return;
  Check(H5Gclose(g), "cannot close group " + path);
}

void H5Writer::WriteRaw(const std::string& path, const std::vector<std::uint64_t>& dims, long type,
                        const void* data) {
  if (!ok()) return;
  std::vector<hsize_t> d(dims.begin(), dims.end());
  errno = 0;
  const hid_t space = H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr);
  if (!Check(space, "cannot describe dataset " + path)) return;
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (!Check(dcpl, "cannot create dataset " + path) ||
      !Check(H5Pset_obj_track_times(dcpl, false), "cannot create dataset " + path)) {
    if (dcpl >= 0) H5Pclose(dcpl);
    H5Sclose(space);
    return;
  }
  const hid_t set = H5Dcreate2(file_, path.c_str(), static_cast<hid_t>(type), space, H5P_DEFAULT,
                               dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  hsize_t count = 1;
  for (hsize_t x : d) count *= x;
  if (Check(set, "cannot create dataset " + path)) {
    if (count > 0 &&
        Check(H5Dwrite(set, static_cast<hid_t>(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
              "cannot write dataset " + path)) {
      Remember(path, data, count * H5Tget_size(static_cast<hid_t>(type)));
    } else if (count == 0) {
      Remember(path, data, 0);
    }
    // Closing writes what HDF5 still buffers (its sieve buffer): a full disk shows here.
    Check(H5Dclose(set), "cannot write dataset " + path);
  }
  Check(H5Sclose(space), "cannot close a dataspace of " + path);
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
void H5Writer::Write(const std::string& path, const std::vector<std::uint64_t>& dims,
                     const std::int64_t* data) {
  WriteRaw(path, dims, H5T_NATIVE_INT64, data);
}
void H5Writer::Write(const std::string& path, const std::vector<std::uint64_t>& dims,
                     const std::uint64_t* data) {
  WriteRaw(path, dims, H5T_NATIVE_UINT64, data);
}

void H5Writer::WriteBool(const std::string& path, const std::vector<std::uint64_t>& dims,
                         const std::uint8_t* data) {
  if (!ok()) return;
  // h5py's layout of numpy bool: an enum over int8 with members FALSE and TRUE.
  const hid_t type = H5Tenum_create(H5T_NATIVE_INT8);
  const std::int8_t no = 0, yes = 1;
  if (!Check(type, "cannot make the boolean type of " + path) ||
      !Check(H5Tenum_insert(type, "FALSE", &no), "cannot make the boolean type of " + path) ||
      !Check(H5Tenum_insert(type, "TRUE", &yes), "cannot make the boolean type of " + path)) {
    if (type >= 0) H5Tclose(type);
    return;
  }
  WriteRaw(path, dims, type, data);
  Check(H5Tclose(type), "cannot close the boolean type of " + path);
}

namespace {

// A fixed-length UTF-8 string type of `width` bytes, NUL padded; -1 on error.
hid_t StringType(std::size_t width) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  if (type < 0) return type;
  if (H5Tset_size(type, width) < 0 || H5Tset_strpad(type, H5T_STR_NULLPAD) < 0 ||
      H5Tset_cset(type, H5T_CSET_UTF8) < 0) {
    H5Tclose(type);
    return -1;
  }
  return type;
}

// A variable-length UTF-8 string type; -1 on error.
hid_t VlenStringType() {
  const hid_t type = H5Tcopy(H5T_C_S1);
  if (type < 0) return type;
  if (H5Tset_size(type, H5T_VARIABLE) < 0 || H5Tset_cset(type, H5T_CSET_UTF8) < 0) {
    H5Tclose(type);
    return -1;
  }
  return type;
}

}  // namespace

void H5Writer::WriteText(const std::string& path, const std::string& text) {
  if (!ok()) return;
  errno = 0;
  const hid_t type = VlenStringType();
  if (!Check(type, "cannot make the string type of " + path)) return;
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (Check(space, "cannot describe dataset " + path) &&
      Check(dcpl, "cannot create dataset " + path) &&
      Check(H5Pset_obj_track_times(dcpl, false), "cannot create dataset " + path)) {
    const hid_t set = H5Dcreate2(file_, path.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (Check(set, "cannot create dataset " + path)) {
      const char* chars = text.c_str();
      if (Check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &chars),
                "cannot write dataset " + path)) {
        Remember(path, text.data(), text.size(), true);
      }
      Check(H5Dclose(set), "cannot write dataset " + path);
    }
  }
  if (dcpl >= 0) H5Pclose(dcpl);
  if (space >= 0) H5Sclose(space);
  Check(H5Tclose(type), "cannot close the string type of " + path);
}

void H5Writer::Write(const std::string& path, const std::vector<std::string>& data) {
  if (!ok()) return;
  size_t width = 1;
  for (const std::string& v : data) width = std::max(width, v.size());
  std::vector<char> buf(width * data.size(), '\0');
  for (size_t i = 0; i < data.size(); ++i)
    std::memcpy(&buf[i * width], data[i].data(), data[i].size());
  const hid_t type = StringType(width);
  if (!Check(type, "cannot make the string type of " + path)) return;
  WriteRaw(path, {data.size()}, type, buf.data());
  Check(H5Tclose(type), "cannot close the string type of " + path);
}

void H5Writer::AttrRaw(const std::string& object, const std::string& name, long type,
                       const std::vector<std::uint64_t>& dims, const void* data,
                       const std::string* text) {
  if (!ok()) return;
  const std::string what = object + "@" + name;
  std::vector<hsize_t> d(dims.begin(), dims.end());
  bool empty = false;
  hsize_t count = 1;
  for (hsize_t x : d) {
    empty = empty || x == 0;
    count *= x;
  }
  errno = 0;
  // An empty list is stored with a null dataspace (h5py reads it as an empty array).
  const hid_t space = empty       ? H5Screate(H5S_NULL)
                      : d.empty() ? H5Screate(H5S_SCALAR)
                                  : H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr);
  if (!Check(space, "cannot describe attribute " + what)) return;
  const hid_t attr =
      H5Acreate_by_name(file_, object.c_str(), name.c_str(), static_cast<hid_t>(type), space,
                        H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (Check(attr, "cannot write attribute " + what)) {
    if (empty) {
      Remember(what, data, 0);
    } else if (Check(H5Awrite(attr, static_cast<hid_t>(type), data),
                     "cannot write attribute " + what)) {
      if (text != nullptr) {
        Remember(what, text->data(), text->size(), true);
      } else {
        Remember(what, data, count * H5Tget_size(static_cast<hid_t>(type)));
      }
    }
    Check(H5Aclose(attr), "cannot write attribute " + what);
  }
  Check(H5Sclose(space), "cannot close a dataspace of " + what);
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
  const hid_t type = VlenStringType();
  if (!Check(type, "cannot make the string type of " + object + "@" + name)) return;
  const char* chars = value.c_str();
  AttrRaw(object, name, type, {}, &chars, &value);
  Check(H5Tclose(type), "cannot close the string type of " + object + "@" + name);
}

void H5Writer::Attr(const std::string& object, const std::string& name,
                    const std::vector<std::string>& value) {
  if (!ok()) return;
  size_t width = 1;
  for (const std::string& v : value) width = std::max(width, v.size());
  std::vector<char> buf(width * value.size(), '\0');
  for (size_t i = 0; i < value.size(); ++i)
    std::memcpy(&buf[i * width], value[i].data(), value[i].size());
  const hid_t type = StringType(width);
  if (!Check(type, "cannot make the string type of " + object + "@" + name)) return;
  AttrRaw(object, name, type, {value.size()}, buf.data());
  Check(H5Tclose(type), "cannot close the string type of " + object + "@" + name);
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
  errno = 0;
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  if (!Check(space, "cannot describe dataset " + path)) return -1;
  const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  bool made = Check(plist, "cannot create the layout of " + path) &&
              Check(H5Pset_obj_track_times(plist, false), "cannot create dataset " + path) &&
              Check(H5Pset_chunk(plist, static_cast<int>(cdims.size()), cdims.data()),
                    "cannot set the chunks of " + path);
  if (made && deflate_level > 0) {
    // Shuffle groups the bytes of each significance together, which is what
    // makes deflate effective on doubles and small integers.
    made = Check(H5Pset_shuffle(plist), "cannot set the shuffle filter of " + path) &&
           Check(H5Pset_deflate(plist, static_cast<unsigned>(deflate_level)),
                 "cannot set the deflate filter of " + path);
  }
  hid_t set = -1;
  if (made) {
    set = H5Dcreate2(file_, path.c_str(), NativeType(type), space, H5P_DEFAULT, plist, H5P_DEFAULT);
    made = Check(set, "cannot create dataset " + path);
  }
  if (plist >= 0) Check(H5Pclose(plist), "cannot close the layout of " + path);
  Check(H5Sclose(space), "cannot close a dataspace of " + path);
  if (!made || !ok()) {
    if (set >= 0) H5Dclose(set);
    return -1;
  }
  streams_.push_back({set, NativeType(type), std::vector<std::uint64_t>(dims.begin(), dims.end()),
                      path, kFnvBasis, 0});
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
  errno = 0;
  if (!Check(H5Dset_extent(s.id, newdims.data()), "cannot extend dataset " + s.path)) return;
  const hid_t fspace = H5Dget_space(s.id);
  if (!Check(fspace, "cannot select rows of dataset " + s.path)) return;
  const hid_t mspace = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
  if (Check(mspace, "cannot describe rows of dataset " + s.path) &&
      Check(
          H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
          "cannot select rows of dataset " + s.path) &&
      Check(H5Dwrite(s.id, s.type, mspace, fspace, H5P_DEFAULT, data),
            "cannot write dataset " + s.path)) {
    std::uint64_t elems = 1;
    for (hsize_t c : count) elems *= c;
    const std::uint64_t bytes = elems * H5Tget_size(s.type);
    s.hash = Fnv1a64(data, bytes, s.hash);
    s.bytes += bytes;
  }
  if (mspace >= 0) Check(H5Sclose(mspace), "cannot close a dataspace of " + s.path);
  Check(H5Sclose(fspace), "cannot close a dataspace of " + s.path);
  s.dims[0] = newdims[0];
}

void H5Writer::CloseStreams() {
  for (Stream& s : streams_) {
    if (s.id < 0) continue;
    // Closing writes the chunks HDF5 still caches: a full disk shows here.
    errno = 0;
    Check(H5Dclose(s.id), "cannot write dataset " + s.path);
    s.id = -1;
    written_.push_back({s.path, s.hash, s.bytes});
  }
}

namespace {

// Reads dataset `set` (all of it, in slabs of about 8 MiB along its first
// axis) and returns the FNV-1a checksum of its bytes; false on a read error.
bool HashDataset(hid_t set, std::uint64_t* hash, std::uint64_t* bytes) {
  const hid_t type = H5Dget_type(set);
  const hid_t space = H5Dget_space(set);
  bool good = type >= 0 && space >= 0;
  *hash = kFnvBasis;
  *bytes = 0;
  const int rank = good ? H5Sget_simple_extent_ndims(space) : -1;
  good = good && rank >= 0;
  if (good) {
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    const std::uint64_t elem = H5Tget_size(type);
    std::uint64_t row = elem;  // Bytes of one index of the first axis.
    for (int k = 1; k < rank; ++k) row *= dims[k];
    const std::uint64_t n0 = rank == 0 ? 1 : dims[0];
    const std::uint64_t step =
        rank == 0 ? 1
                  : std::max<std::uint64_t>(
                        1, (std::uint64_t{8} << 20) / std::max<std::uint64_t>(row, 1));
    std::vector<unsigned char> buf;
    for (std::uint64_t first = 0; good && first < n0 && row > 0; first += step) {
      const std::uint64_t rows = std::min(step, n0 - first);
      buf.resize(rows * row);
      if (rank == 0) {
        good = H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0;
      } else {
        std::vector<hsize_t> start(rank, 0), count(dims);
        start[0] = first;
        count[0] = rows;
        const hid_t fspace = H5Scopy(space);
        const hid_t mspace = H5Screate_simple(rank, count.data(), nullptr);
        good = fspace >= 0 && mspace >= 0 &&
               H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(),
                                   nullptr) >= 0 &&
               H5Dread(set, type, mspace, fspace, H5P_DEFAULT, buf.data()) >= 0;
        if (mspace >= 0) H5Sclose(mspace);
        if (fspace >= 0) H5Sclose(fspace);
      }
      *hash = Fnv1a64(buf.data(), buf.size(), *hash);
      *bytes += buf.size();
    }
  }
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  return good;
}

// Reads the scalar variable-length string of a dataset (`attr` < 0) or an
// attribute and returns the FNV-1a checksum of its characters.
bool HashText(hid_t set, hid_t attr, std::uint64_t* hash, std::uint64_t* bytes) {
  const hid_t type = VlenStringType();
  char* chars = nullptr;
  bool good =
      type >= 0 && (attr >= 0 ? H5Aread(attr, type, &chars)
                              : H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &chars)) >= 0;
  // HDF5 may hand back an empty string as a null pointer.
  const std::uint64_t n = good && chars != nullptr ? std::strlen(chars) : 0;
  *hash = Fnv1a64(chars, n, kFnvBasis);
  *bytes = n;
  if (chars != nullptr) H5free_memory(chars);
  if (type >= 0) H5Tclose(type);
  return good;
}

bool HashAttribute(hid_t attr, std::uint64_t* hash, std::uint64_t* bytes) {
  const hid_t type = H5Aget_type(attr);
  const hid_t space = H5Aget_space(attr);
  bool good = type >= 0 && space >= 0;
  const hssize_t n = good ? H5Sget_simple_extent_npoints(space) : -1;
  good = good && n >= 0;
  std::vector<unsigned char> buf(good ? static_cast<std::size_t>(n) * H5Tget_size(type) : 0);
  if (good && !buf.empty()) good = H5Aread(attr, type, buf.data()) >= 0;
  *hash = Fnv1a64(buf.data(), buf.size(), kFnvBasis);
  *bytes = buf.size();
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  return good;
}

}  // namespace

bool H5Writer::Verify() {
  const hid_t file = H5Fopen(tmp_path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) {
    H5Eclear2(H5E_DEFAULT);
    Fail("verification failed: the written file cannot be reopened");
    return false;
  }
  for (const Written& w : written_) {
    std::uint64_t hash = 0, bytes = 0;
    bool good = false;
    const std::size_t at = w.object.rfind('@');
    if (at == std::string::npos) {
      const hid_t set = H5Dopen2(file, w.object.c_str(), H5P_DEFAULT);
      good =
          set >= 0 && (w.text ? HashText(set, -1, &hash, &bytes) : HashDataset(set, &hash, &bytes));
      if (set >= 0) H5Dclose(set);
    } else {
      const hid_t attr = H5Aopen_by_name(file, w.object.substr(0, at).c_str(),
                                         w.object.substr(at + 1).c_str(), H5P_DEFAULT, H5P_DEFAULT);
      good = attr >= 0 &&
             (w.text ? HashText(-1, attr, &hash, &bytes) : HashAttribute(attr, &hash, &bytes));
      if (attr >= 0) H5Aclose(attr);
    }
    if (!good || hash != w.hash || bytes != w.bytes) {
      H5Eclear2(H5E_DEFAULT);
      Fail("verification failed: " + w.object +
           (good ? " reads back different from what was written" : " cannot be read back"));
      break;
    }
  }
  if (H5Fclose(file) < 0) H5Eclear2(H5E_DEFAULT);
  return ok();
}

bool H5Writer::Commit() {
  if (committed_) return true;
  CloseStreams();
  if (ok()) {
    errno = 0;
    Check(H5Fflush(file_, H5F_SCOPE_LOCAL), "cannot flush " + tmp_path_);
  }
  if (ok()) {
    errno = 0;
    const herr_t closed = H5Fclose(file_);
    file_ = -1;  // Even when the close failed: never closed twice (see Abandon).
    Check(closed, "cannot close " + tmp_path_);
  }
  if (ok()) {
    // The data on the device before the name: a crash never leaves a renamed, empty file.
    const int fd = ::open(tmp_path_.c_str(), O_RDONLY);
    if (fd < 0 || ::fsync(fd) != 0) {
      Fail("cannot flush " + tmp_path_ + " to disk (" + std::strerror(errno) + ")");
    }
    if (fd >= 0) ::close(fd);
  }
  if (ok()) Verify();
  if (ok() && std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    Fail(std::string("cannot rename temporary file (") + std::strerror(errno) + ")");
  }
  if (!ok()) {
    Abandon();
    std::remove(tmp_path_.c_str());
    return false;
  }
  committed_ = true;
  Unregister(slot_);
  slot_ = -1;
  // The rename on the device too (best effort: the file itself is complete).
  const std::size_t slash = path_.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : path_.substr(0, slash + 1);
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

}  // namespace safeqp
