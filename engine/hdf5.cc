#include "engine/hdf5.h"

#include <mutex>

#include "core/error.h"

namespace socnav::h5 {
namespace {

// HDF5 prints its error stack to stderr by default; we report errors ourselves.
void QuietErrors() {
  static std::once_flag once;
  std::call_once(once, [] {
    H5open();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
}

}  // namespace

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    Close();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = -1;
  }
  return *this;
}

void Handle::Close() {
  if (id_ >= 0 && closer_) closer_(id_);
  id_ = -1;
}

void Location::Fail(const std::string& what) const { throw InputError(*file_path_, what); }

std::string Location::ChildName(const std::string& child) const {
  return (name_ == "/" ? "/" : name_ + "/") + child;
}

bool Location::Has(const std::string& child) const {
  return H5Lexists(id(), child.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> Location::Children() const {
  H5G_info_t info;
  if (H5Gget_info(id(), &info) < 0) Fail("cannot list " + name_);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) Fail("cannot list " + name_);
    std::string s(size_t(len) + 1, '\0');
    H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, s.data(), s.size(), H5P_DEFAULT);
    s.resize(size_t(len));
    names.push_back(std::move(s));
  }
  return names;
}

Group Location::CreateGroup(const std::string& child) const {
  Handle h(H5Gcreate2(id(), child.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!h.valid()) Fail("cannot create group " + ChildName(child));
  return Group(std::move(h), file_path_, ChildName(child));
}

Group Location::OpenGroup(const std::string& child) const {
  if (!Has(child)) Fail("no group " + ChildName(child));
  Handle h(H5Gopen2(id(), child.c_str(), H5P_DEFAULT), H5Gclose);
  if (!h.valid()) Fail("cannot open group " + ChildName(child));
  return Group(std::move(h), file_path_, ChildName(child));
}

void Location::Remove(const std::string& child) const {
  if (H5Ldelete(id(), child.c_str(), H5P_DEFAULT) < 0) Fail("cannot remove " + ChildName(child));
}

void Location::WriteRaw(const std::string& dataset, hid_t mem_type, hid_t file_type,
                        const void* data, const std::vector<size_t>& dims) const {
  if (dims.empty()) Fail("dataset " + ChildName(dataset) + " needs at least one dimension");
  std::vector<hsize_t> hd(dims.begin(), dims.end());
  Handle space(H5Screate_simple(int(hd.size()), hd.data(), nullptr), H5Sclose);
  if (!space.valid()) Fail("cannot make the dataspace of " + ChildName(dataset));
  Handle ds(H5Dcreate2(id(), dataset.c_str(), file_type, space.id(), H5P_DEFAULT, H5P_DEFAULT,
                       H5P_DEFAULT),
            H5Dclose);
  if (!ds.valid()) Fail("cannot create dataset " + ChildName(dataset));
  size_t n = 1;
  for (size_t d : dims) n *= d;
  // HDF5 refuses a null buffer even for an empty selection.
  if (n > 0 && H5Dwrite(ds.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    Fail("cannot write dataset " + ChildName(dataset));
}

std::vector<size_t> Location::Shape(const std::string& dataset) const {
  if (!Has(dataset)) Fail("no dataset " + ChildName(dataset));
  Handle ds(H5Dopen2(id(), dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) Fail("cannot open dataset " + ChildName(dataset));
  Handle space(H5Dget_space(ds.id()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank < 0) Fail("cannot read the shape of " + ChildName(dataset));
  std::vector<hsize_t> hd(static_cast<size_t>(rank));
  H5Sget_simple_extent_dims(space.id(), hd.data(), nullptr);
  return std::vector<size_t>(hd.begin(), hd.end());
}

void Location::ReadRaw(const std::string& dataset, hid_t mem_type, void* data, size_t count) const {
  Handle ds(H5Dopen2(id(), dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) Fail("cannot open dataset " + ChildName(dataset));
  if (count > 0 && H5Dread(ds.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    Fail("cannot read dataset " + ChildName(dataset));
}

bool Location::HasAttr(const std::string& attr) const { return H5Aexists(id(), attr.c_str()) > 0; }

std::vector<std::string> Location::AttrNames() const {
  H5O_info_t info;
  if (H5Oget_info2(id(), &info, H5O_INFO_NUM_ATTRS) < 0) Fail("cannot list attributes of " + name_);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    const ssize_t len =
        H5Aget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) Fail("cannot list attributes of " + name_);
    std::string s(size_t(len) + 1, '\0');
    H5Aget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, s.data(), s.size(), H5P_DEFAULT);
    s.resize(size_t(len));
    names.push_back(std::move(s));
  }
  return names;
}

void Location::ReplaceAttr(const std::string& attr, hid_t file_type, hid_t mem_type,
                           const void* value) const {
  if (HasAttr(attr) && H5Adelete(id(), attr.c_str()) < 0)
    Fail("cannot replace attribute " + attr + " of " + name_);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(id(), attr.c_str(), file_type, space.id(), H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid() || H5Awrite(a.id(), mem_type, value) < 0)
    Fail("cannot write attribute " + attr + " of " + name_);
}

void Location::SetAttr(const std::string& attr, int64_t value) const {
  ReplaceAttr(attr, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void Location::SetAttr(const std::string& attr, double value) const {
  ReplaceAttr(attr, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void Location::SetAttr(const std::string& attr, const std::string& value) const {
  // Fixed-length, null-padded: readable by h5py and h5dump as a plain string. Size 0 is invalid.
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.id(), std::max<size_t>(1, value.size()));
  H5Tset_strpad(type.id(), H5T_STR_NULLPAD);
  std::string padded = value;
  if (padded.empty()) padded.push_back('\0');
  ReplaceAttr(attr, type.id(), type.id(), padded.data());
}

Handle Location::OpenAttr(const std::string& attr) const {
  if (!HasAttr(attr)) Fail("no attribute " + attr + " on " + name_);
  Handle a(H5Aopen(id(), attr.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.valid()) Fail("cannot open attribute " + attr + " of " + name_);
  return a;
}

int64_t Location::IntAttr(const std::string& attr) const {
  Handle a = OpenAttr(attr);
  int64_t v = 0;
  if (H5Aread(a.id(), H5T_NATIVE_INT64, &v) < 0)
    Fail("attribute " + attr + " of " + name_ + " is not an integer");
  return v;
}

double Location::DoubleAttr(const std::string& attr) const {
  Handle a = OpenAttr(attr);
  double v = 0;
  if (H5Aread(a.id(), H5T_NATIVE_DOUBLE, &v) < 0)
    Fail("attribute " + attr + " of " + name_ + " is not a number");
  return v;
}

std::string Location::StringAttr(const std::string& attr) const {
  Handle a = OpenAttr(attr);
  Handle type(H5Aget_type(a.id()), H5Tclose);
  if (H5Tget_class(type.id()) != H5T_STRING || H5Tis_variable_str(type.id()) > 0)
    Fail("attribute " + attr + " of " + name_ + " is not a fixed-length string");
  std::string s(H5Tget_size(type.id()), '\0');
  if (H5Aread(a.id(), type.id(), s.data()) < 0)
    Fail("cannot read attribute " + attr + " of " + name_);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

File File::Create(const std::filesystem::path& path) {
  QuietErrors();
  Handle h(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!h.valid()) throw InputError(path.string(), "cannot create HDF5 file");
  return File(std::move(h), std::make_shared<const std::string>(path.string()), "/");
}

File File::Open(const std::filesystem::path& path, bool writable) {
  QuietErrors();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw MissingFileError(path.string(), "no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError(path.string(), "not an HDF5 file (or damaged)");
  Handle h(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!h.valid()) throw InputError(path.string(), "cannot open HDF5 file (damaged?)");
  return File(std::move(h), std::make_shared<const std::string>(path.string()), "/");
}

void File::Flush() const {
  if (H5Fflush(id(), H5F_SCOPE_GLOBAL) < 0) Fail("flush failed");
}

}  // namespace socnav::h5
