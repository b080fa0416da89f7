// Small RAII and checking layer over the HDF5 C API, private to convert/.
// Every failure becomes an amrcast::FormatError naming the file and the dataset.
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

#include "common/error.h"

namespace amrcast::flash::h5 {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Id {
 public:
  using Closer = herr_t (*)(hid_t);
  Id() = default;
  Id(hid_t id, Closer close) : id_(id), close_(close) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Id() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// Owners for each kind of id: h5::file(H5Fopen(...)), h5::dataset(H5Dopen2(...)), ...
template <herr_t (*Close)(hid_t)>
Id owned(hid_t id) {
  return Id(id, Close);
}
inline constexpr Id (*file)(hid_t) = &owned<H5Fclose>;
inline constexpr Id (*dataset)(hid_t) = &owned<H5Dclose>;
inline constexpr Id (*space)(hid_t) = &owned<H5Sclose>;
inline constexpr Id (*type)(hid_t) = &owned<H5Tclose>;
inline constexpr Id (*plist)(hid_t) = &owned<H5Pclose>;
inline constexpr Id (*attr)(hid_t) = &owned<H5Aclose>;

// Turns off HDF5's own error-stack printing once per process: amrcast reports errors itself.
void silenceErrors();

bool exists(hid_t loc, const std::string& name);
// The names of the datasets directly in a group, in the file's order.
std::vector<std::string> datasetNames(hid_t group);
std::vector<hsize_t> shape(hid_t ds);
std::string shapeString(const std::vector<hsize_t>& s);
H5T_class_t typeClass(hid_t ds);
std::size_t typeSize(hid_t ds);

// Fixed-length string type of `size` bytes, null-terminated (FLASH's S4, S80, S400).
Id stringType(std::size_t size);

// A variable-length string type (h5py's for Python strings), and whether a compound type's
// member is one.
Id variableStringType();
bool memberIsVariableString(hid_t compound, const char* member);
// A variable-length string read into a fixed buffer of `size` bytes, NUL-terminated and cut to
// fit; a null pointer as "".
void copyString(const char* from, char* to, std::size_t size);

// Every element of a string dataset, fixed-length (FLASH writes these; bytes after the first
// NUL dropped) or variable-length (as h5py writes Python strings; a null pointer reads as "").
// False if HDF5 cannot read it.
bool readStrings(hid_t ds, std::vector<std::string>* out);

}  // namespace amrcast::flash::h5
