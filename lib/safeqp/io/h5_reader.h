// Minimal read-only HDF5 access for safeqp's own files (traces, maps, sweep
// tables): group members, attributes and datasets as doubles (booleans as 0
// and 1) or strings.
// Errors are reported as strings (HDF5's error stack is silenced), never
// thrown. Not thread-safe (HDF5 on Debian is built without thread safety).
#ifndef SAFEQP_IO_H5_READER_H_
#define SAFEQP_IO_H5_READER_H_

#include <cstdint>
#include <string>
#include <vector>

namespace safeqp {

class H5Reader {
 public:
  /// Opens `path` read-only; check ok() / error() ("not an HDF5 file", ...).
  explicit H5Reader(const std::string& path);
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;

  bool ok() const { return file_ >= 0; }
  const std::string& error() const { return error_; }

  /// True when `path` names a group / a dataset ("/" is the root group).
  bool IsGroup(const std::string& path) const;
  bool IsDataset(const std::string& path) const;
  /// Names of the members of group `path`, in name order (empty if none).
  std::vector<std::string> Members(const std::string& path) const;
  /// Names of the attributes of the object at `path`, in name order.
  std::vector<std::string> AttrNames(const std::string& path) const;
  /// True when the attribute is a (fixed- or variable-length) string or strings.
  bool AttrIsString(const std::string& path, const std::string& name) const;

  /// A numeric attribute (any integer, float or enum type: a boolean reads as
  /// 0 or 1), flattened; false when absent or not numeric.
  bool ReadAttr(const std::string& path, const std::string& name, std::vector<double>* out) const;
  /// A string attribute (one string or a list, fixed- or variable-length); false when absent
  /// or not text.
  bool ReadAttr(const std::string& path, const std::string& name,
                std::vector<std::string>* out) const;
  /// A numeric dataset (any integer, float or enum type: a boolean reads as 0
  /// or 1), flattened row-major, with its shape.
  bool ReadDataset(const std::string& path, std::vector<double>* out,
                   std::vector<std::uint64_t>* dims) const;
  /// A dataset of strings (1-D, or one variable-length string: a scalar).
  bool ReadDataset(const std::string& path, std::vector<std::string>* out) const;
  /// True when the dataset's elements are strings.
  bool DatasetIsString(const std::string& path) const;

 private:
  std::int64_t file_ = -1;
  std::string error_;
};

}  // namespace safeqp

#endif  // SAFEQP_IO_H5_READER_H_
