// Minimal HDF5 writer for safeqp outputs (C API, RAII).
//
// Objects carry no modification times (H5Pset_obj_track_times off), so the
// same content gives the same bytes. Files use the HDF5 1.8 file format
// (H5Pset_libver_bounds V18..V18): it stores attributes of any size (dense attribute storage;
// the 1.6 default limits an object's attributes to 64 KiB, too little for the scenario text of a
// crowd), and every HDF5 >= 1.8 reads it (h5py on Debian 12: 1.10.8). A single string (an
// attribute, or a text dataset of WriteText) is a variable-length UTF-8 string: h5py reads it as
// str, h5dump prints it as text, and its bytes live in the global heap, so it may be of any
// size in any format. Lists of strings are fixed-length UTF-8 strings. Files are created under a
// temporary name "<path>.tmp-<pid>" and renamed to <path> by Commit(); a writer destroyed without
// Commit() removes its temporary file, so an interrupted run never leaves a half-written <path>.
// Nothing lost: the result of every HDF5 call is checked (the first failure
// is kept, with the system's reason, e.g. "No space left on device"), and
// Commit() flushes the file, closes it, fsyncs it, then reopens it and reads
// back every dataset and attribute, comparing a checksum of its bytes with
// what was written, before the rename; on any failure the temporary file is
// removed and a previous <path> stays as it was. InstallTemporaryCleanup()
// removes the temporary files of live writers on SIGINT/SIGTERM too.
// Errors are reported as strings (HDF5's own error stack is silenced), never
// thrown. Not thread-safe: one writer per thread, and HDF5 itself is built
// without thread safety on Debian, so serialise access from several threads.
#ifndef SAFEQP_IO_H5_WRITER_H_
#define SAFEQP_IO_H5_WRITER_H_

#include <cstdint>
#include <string>
#include <vector>

namespace safeqp {

class H5Writer {
 public:
  /// Opens "<path>.tmp-<pid>" for writing; check ok() / error().
  explicit H5Writer(const std::string& path);
  ~H5Writer();
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

  /// Creates group `path` (parents must exist), e.g. "/rp" or "/rp/feasible_set".
  void Group(const std::string& path);
  /// Writes a dataset of the given shape (row-major, product of dims = size).
  void Write(const std::string& path, const std::vector<std::uint64_t>& dims, const double* data);
  void Write(const std::string& path, const std::vector<std::uint64_t>& dims,
             const std::int32_t* data);
  void Write(const std::string& path, const std::vector<std::uint64_t>& dims,
             const std::int8_t* data);
  void Write(const std::string& path, const std::vector<std::uint64_t>& dims,
             const std::uint8_t* data);
  void Write(const std::string& path, const std::vector<std::uint64_t>& dims,
             const std::int64_t* data);
  void Write(const std::string& path, const std::vector<std::uint64_t>& dims,
             const std::uint64_t* data);
  /// A dataset of booleans (0 or 1): an 8-bit HDF5 enum {FALSE = 0, TRUE = 1},
  /// which h5py (and so pandas) reads as numpy bool.
  void WriteBool(const std::string& path, const std::vector<std::uint64_t>& dims,
                 const std::uint8_t* data);
  /// A 1-D dataset of fixed-length strings (h5py reads bytes; .astype(str) decodes).
  void Write(const std::string& path, const std::vector<std::string>& data);
  /// A scalar dataset holding one variable-length UTF-8 string of any size
  /// (a scenario or journal text; h5py reads bytes, .asstr()[()] decodes).
  void WriteText(const std::string& path, const std::string& text);
  /// The `units` attribute of a dataset (SI; "1" for a dimensionless number, "" for text).
  void Units(const std::string& path, const std::string& units) { Attr(path, "units", units); }
  /// Attributes on the object at `object` ("/" for the file); a string is variable-length UTF-8.
  void Attr(const std::string& object, const std::string& name, double value);
  void Attr(const std::string& object, const std::string& name, std::int64_t value);
  void Attr(const std::string& object, const std::string& name, const std::string& value);
  void Attr(const std::string& object, const std::string& name, const std::vector<double>& value);
  void Attr(const std::string& object, const std::string& name,
            const std::vector<std::int64_t>& value);

  /// Attribute holding a list of strings (fixed-length HDF5 strings).
  void Attr(const std::string& object, const std::string& name,
            const std::vector<std::string>& value);

  /// Element types of streamed datasets.
  enum class Type { kDouble, kInt8, kInt32, kUInt8 };
  /// Creates an extendible dataset of shape (0, inner...) stored in chunks of
  /// shape `chunk` (1 + inner.size() entries, each >= 1; chunk[0] rows along
  /// the growing axis). With `deflate_level` in 1..9 the chunks pass the
  /// shuffle filter, then deflate (zlib) at that level; 0 stores them raw.
  /// Returns a handle for AppendRows (-1 on error).
  int OpenStream(const std::string& path, Type type, const std::vector<std::uint64_t>& inner,
                 const std::vector<std::uint64_t>& chunk, int deflate_level);
  /// Appends `rows` rows (row-major, each the product of inner dims) to a
  /// stream. Appending whole chunks (rows a multiple of chunk[0]) lets HDF5
  /// compress each chunk once.
  void AppendRows(int stream, std::uint64_t rows, const void* data);

  /// Flushes, closes, fsyncs, verifies (reads every dataset and attribute
  /// back) and renames to the final path. Returns false on error, having
  /// removed the temporary file.
  bool Commit();

  /// The temporary file's name ("<path>.tmp-<pid>").
  const std::string& temporary_path() const { return tmp_path_; }

 private:
  void WriteRaw(const std::string& path, const std::vector<std::uint64_t>& dims, long type,
                const void* data);
  /// `text`, when given, is what a variable-length string attribute holds
  /// (its checksum is taken over the text, not over the pointer in `data`).
  void AttrRaw(const std::string& object, const std::string& name, long type,
               const std::vector<std::uint64_t>& dims, const void* data,
               const std::string* text = nullptr);
  void Fail(const std::string& what);
  /// Fails with `what` and HDF5's reason when `status` < 0; returns status >= 0.
  bool Check(long status, const std::string& what);
  /// Records the checksum of `bytes` bytes written to `object` (a dataset, or
  /// "object@name" for an attribute) for Commit()'s verification; `text` when
  /// the object is a variable-length string holding those bytes.
  void Remember(const std::string& object, const void* data, std::uint64_t bytes,
                bool text = false);
  /// Reads every remembered object back from the closed temporary file.
  bool Verify();
  /// Closes the file after a failure, so that HDF5 holds no dirty state of it.
  void Abandon();

  struct Stream {
    std::int64_t id;
    std::int64_t type;
    std::vector<std::uint64_t> dims;  // current shape
    std::string path;
    std::uint64_t hash;  // FNV-1a of the bytes appended so far
    std::uint64_t bytes;
  };
  void CloseStreams();

  /// Checksum and size of one written object.
  struct Written {
    std::string object;
    std::uint64_t hash;
    std::uint64_t bytes;
    bool text = false;  ///< A variable-length string: checked by its characters.
  };
  std::vector<Written> written_;
  std::vector<Stream> streams_;
  std::string path_;
  std::string tmp_path_;
  std::int64_t file_ = -1;
  bool committed_ = false;
  int slot_ = -1;  // Index in the registry of InstallTemporaryCleanup.
  std::string error_;
};

/// Installs SIGINT and SIGTERM handlers that remove the temporary file of
/// every live H5Writer and then end the process the way the signal would
/// have (default action, re-raised). Commands that handle these signals
/// themselves restore the previous handler when they are done. Also turns off
/// HDF5's exit-time cleanup (H5dont_atexit), which crashes on a file whose
/// close failed. Call once, first thing in main(), before any HDF5 call.
void InstallTemporaryCleanup();

/// Adds `path` to the files InstallTemporaryCleanup's handler removes (at most
/// 16 at a time, paths < 4096 bytes); returns a slot for
/// UnregisterRemoveOnSignal, or -1 when none is free. Thread-safe.
int RegisterRemoveOnSignal(const std::string& path);
/// Forgets a slot of RegisterRemoveOnSignal (-1: nothing).
void UnregisterRemoveOnSignal(int slot);

}  // namespace safeqp

#endif  // SAFEQP_IO_H5_WRITER_H_
