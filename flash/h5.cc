// HDF5 helpers; see h5.h.
#include "flash/h5.h"

#include <cstring>
#include <mutex>
#include <sstream>

namespace amrcast::flash::h5 {

void silenceErrors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

bool exists(hid_t loc, const std::string& name) {
  return H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0 &&
         H5Oexists_by_name(loc, name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> datasetNames(hid_t group) {
  std::vector<std::string> names;
  // HDF5 1.10's API (Debian 12).
  auto visit = [](hid_t loc, const char* name, const H5L_info_t*, void* data) -> herr_t {
    H5O_info_t info;
    if (H5Oget_info_by_name2(loc, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) >= 0 &&
        info.type == H5O_TYPE_DATASET)
      static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  };
  H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, nullptr, visit, &names);
  return names;
}

std::vector<hsize_t> shape(hid_t ds) {
  Id sp = space(H5Dget_space(ds));
  if (!sp) return {};
  const int n = H5Sget_simple_extent_ndims(sp.get());
  if (n < 0) return {};
  std::vector<hsize_t> dims(static_cast<std::size_t>(n));
  if (n > 0) H5Sget_simple_extent_dims(sp.get(), dims.data(), nullptr);
  return dims;
}

std::string shapeString(const std::vector<hsize_t>& s) {
  std::ostringstream o;
  o << "(";
  for (std::size_t i = 0; i < s.size(); ++i) o << (i ? ", " : "") << s[i];
  o << ")";
  return o.str();
}

H5T_class_t typeClass(hid_t ds) {
  Id t = type(H5Dget_type(ds));
  return t ? H5Tget_class(t.get()) : H5T_NO_CLASS;
}

std::size_t typeSize(hid_t ds) {
  Id t = type(H5Dget_type(ds));
  return t ? H5Tget_size(t.get()) : 0;
}

Id stringType(std::size_t size) {
  Id t = type(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), size);
  H5Tset_strpad(t.get(), H5T_STR_NULLTERM);
  return t;
}

Id variableStringType() {
  Id t = type(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  return t;
}

bool memberIsVariableString(hid_t compound, const char* member) {
  const int i = H5Tget_member_index(compound, member);
  if (i < 0) return false;
  Id m = type(H5Tget_member_type(compound, static_cast<unsigned>(i)));
  return m && H5Tis_variable_str(m.get()) > 0;
}

void copyString(const char* from, char* to, std::size_t size) {
  const std::size_t n = from ? strnlen(from, size - 1) : 0;
  if (n) std::memcpy(to, from, n);
  to[n] = '\0';
}

bool readStrings(hid_t ds, std::vector<std::string>* out) {
  out->clear();
  const std::vector<hsize_t> s = shape(ds);
  hsize_t n = 1;
  for (hsize_t d : s) n *= d;
  if (n == 0) return true;
  Id fileType = type(H5Dget_type(ds));
  if (!fileType) return false;
  if (H5Tis_variable_str(fileType.get()) > 0) {
    Id mt = variableStringType();
    std::vector<char*> ptrs(n, nullptr);
    if (H5Dread(ds, mt.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0) return false;
    for (char* p : ptrs) out->emplace_back(p ? p : "");
    Id sp = space(H5Dget_space(ds));
    H5Dvlen_reclaim(mt.get(), sp.get(), H5P_DEFAULT, ptrs.data());
    return true;
  }
  const std::size_t width = H5Tget_size(fileType.get());
  std::vector<char> raw(n * (width + 1), '\0');
  Id mt = stringType(width + 1);
  if (H5Dread(ds, mt.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0) return false;
  for (hsize_t i = 0; i < n; ++i) {
    const char* p = raw.data() + i * (width + 1);
    out->emplace_back(p, strnlen(p, width));
  }
  return true;
}

}  // namespace amrcast::flash::h5
