#pragma once
// A thin C++ layer over the HDF5 C API: RAII handles for files, groups, datasets and
// attributes, and typed reads/writes of N-D datasets (float, double, int32, int64, uint64, uint8)
// and scalar attributes (int64, double, string). Errors are InputError naming the file and the
// object.
//
//   h5::File file = h5::File::Create("out.h5");
//   h5::Group g = file.CreateGroup("episodes").CreateGroup("0");
//   g.Write<float>("robot", robot.data(), {steps, 5});
//   g.SetAttr("scene", std::string("Rs"));
//   std::vector<size_t> dims;
//   std::vector<float> back = g.Read<float>("robot", &dims);
//
// The library is not thread-safe in Debian's serial build: use a file from one thread at a time.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace socnav::h5 {

// Owns one hid_t and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Close(); }
  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Close();

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

// Element types a dataset may hold.
template <class T>
struct Type;
template <>
struct Type<float> {
  static hid_t mem() { return H5T_NATIVE_FLOAT; }
  static hid_t file() { return H5T_IEEE_F32LE; }
};
template <>
struct Type<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};
template <>
struct Type<int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
};
template <>
struct Type<int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
};
template <>
struct Type<uint64_t> {
  static hid_t mem() { return H5T_NATIVE_UINT64; }
  static hid_t file() { return H5T_STD_U64LE; }
};
template <>
struct Type<uint8_t> {
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
};

class Group;

// What files and groups share: child groups, datasets and attributes.
class Location {
 public:
  hid_t id() const { return handle_.id(); }
  const std::string& file_path() const { return *file_path_; }
  const std::string& name() const { return name_; }  // path inside the file, for messages

  bool Has(const std::string& child) const;   // a link (group or dataset) of that name exists
  std::vector<std::string> Children() const;  // link names, in name order
  Group CreateGroup(const std::string& child) const;
  Group OpenGroup(const std::string& child) const;
  void Remove(const std::string& child) const;  // unlinks a child (its space is not reclaimed)

  // A dataset of `dims` (row-major, at least one dimension; zero-sized dimensions allowed).
  template <class T>
  void Write(const std::string& dataset, const T* data, const std::vector<size_t>& dims) const {
    WriteRaw(dataset, Type<T>::mem(), Type<T>::file(), data, dims);
  }
  template <class T>
  void Write(const std::string& dataset, const std::vector<T>& data,
             const std::vector<size_t>& dims) const {
    Write<T>(dataset, data.data(), dims);
  }
  // Reads a whole dataset, converting to T; `dims` receives its shape.
  template <class T>
  std::vector<T> Read(const std::string& dataset, std::vector<size_t>* dims = nullptr) const {
    std::vector<size_t> shape = Shape(dataset);
    size_t n = 1;
    for (size_t d : shape) n *= d;
    std::vector<T> out(n);
    ReadRaw(dataset, Type<T>::mem(), out.data(), n);
    if (dims) *dims = shape;
    return out;
  }
  // Reads a whole dataset into caller memory that holds exactly `count` elements; an
  // InputError when the dataset holds another number (a file that does not fit the reader).
  template <class T>
  void ReadTo(const std::string& dataset, T* data, size_t count) const {
    size_t n = 1;
    for (size_t d : Shape(dataset)) n *= d;
    if (n != count)
      Fail("dataset " + ChildName(dataset) + " holds " + std::to_string(n) + " values, expected " +
           std::to_string(count));
    ReadRaw(dataset, Type<T>::mem(), data, n);
  }
  std::vector<size_t> Shape(const std::string& dataset) const;

  // Scalar attributes; setting one that exists replaces it.
  void SetAttr(const std::string& attr, int64_t value) const;
  void SetAttr(const std::string& attr, double value) const;
  void SetAttr(const std::string& attr, const std::string& value) const;
  void SetAttr(const std::string& attr, const char* value) const {
    SetAttr(attr, std::string(value));
  }
  bool HasAttr(const std::string& attr) const;
  std::vector<std::string> AttrNames() const;
  int64_t IntAttr(const std::string& attr) const;
  double DoubleAttr(const std::string& attr) const;
  std::string StringAttr(const std::string& attr) const;

 protected:
  Location(Handle handle, std::shared_ptr<const std::string> file_path, std::string name)
      : handle_(std::move(handle)), file_path_(std::move(file_path)), name_(std::move(name)) {}
  [[noreturn]] void Fail(const std::string& what) const;
  std::string ChildName(const std::string& child) const;
  void WriteRaw(const std::string& dataset, hid_t mem_type, hid_t file_type, const void* data,
                const std::vector<size_t>& dims) const;
  void ReadRaw(const std::string& dataset, hid_t mem_type, void* data, size_t count) const;
  Handle OpenAttr(const std::string& attr) const;
  void ReplaceAttr(const std::string& attr, hid_t file_type, hid_t mem_type,
                   const void* value) const;

  Handle handle_;
  std::shared_ptr<const std::string> file_path_;
  std::string name_;
};

class Group : public Location {
 private:
  friend class Location;
  using Location::Location;
};

class File : public Location {
 public:
  // Create truncates an existing file. Open: read-only unless `writable`.
  static File Create(const std::filesystem::path& path);
  static File Open(const std::filesystem::path& path, bool writable = false);
  // Writes everything buffered to disk (the file stays valid if the process dies afterwards).
  void Flush() const;
  void Close() { handle_.Close(); }

 private:
  using Location::Location;
};

}  // namespace socnav::h5
