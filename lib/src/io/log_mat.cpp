#include "loopsmith/io/log_mat.hpp"

#include <dlfcn.h>
#include <matio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <type_traits>

#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/log_csv.hpp"

namespace loopsmith::io {

namespace {

// libmatio, opened by its soname the first time a MAT-file is read (the build links it not: see
// the top CMakeLists.txt), its functions found by name with their types from matio.h. Opened
// once and never closed; a machine without it reads every CSV log and refuses a MAT-file.
struct Matio {
  decltype(&::Mat_LogInitFunc) log_init = nullptr;
  decltype(&::Mat_Open) open = nullptr;
  decltype(&::Mat_Close) close = nullptr;
  decltype(&::Mat_VarReadNext) read_next = nullptr;
  decltype(&::Mat_VarFree) free = nullptr;
  decltype(&::Mat_VarGetNumberOfFields) number_of_fields = nullptr;
  decltype(&::Mat_VarGetStructFieldnames) field_names = nullptr;
  decltype(&::Mat_VarGetStructFieldByIndex) field_by_index = nullptr;
  std::string error;  ///< why it could not be opened; empty when every function was found
};

const Matio& matio() {
  static const Matio m = [] {
    Matio r;
    void* h = dlopen(LOOPSMITH_MATIO_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* e = dlerror();
      r.error = fmt::format("{} cannot be opened ({})", LOOPSMITH_MATIO_SONAME, e ? e : "no reason given");
      return r;
    }
    auto find = [&](auto& f, const char* name) {
      f = reinterpret_cast<std::remove_reference_t<decltype(f)>>(dlsym(h, name));
      if (!f && r.error.empty()) r.error = fmt::format("{} has no function {}", LOOPSMITH_MATIO_SONAME, name);
    };
    find(r.log_init, "Mat_LogInitFunc");
    find(r.open, "Mat_Open");
    find(r.close, "Mat_Close");
    find(r.read_next, "Mat_VarReadNext");
    find(r.free, "Mat_VarFree");
    find(r.number_of_fields, "Mat_VarGetNumberOfFields");
    find(r.field_names, "Mat_VarGetStructFieldnames");
    find(r.field_by_index, "Mat_VarGetStructFieldByIndex");
    return r;
  }();
  return m;
}

// matio reports through a log function (by default to stderr, and some of its errors abort):
// its messages are kept for ours instead. One reader at a time holds the log.
std::mutex g_matio_mutex;
std::string g_matio_message;
void matio_log(int level, char* message) {
  if (level <= 4 && message) g_matio_message = message;  // errors, criticals and warnings
}

struct MatFile {
  mat_t* mat = nullptr;
  ~MatFile() {
    if (mat) matio().close(mat);
  }
};
struct VarDeleter {
  void operator()(matvar_t* v) const { matio().free(v); }
};
using Var = std::unique_ptr<matvar_t, VarDeleter>;

// The real numbers of a numeric array, in MATLAB's column-major order; false for another class.
bool numbers_of(const matvar_t& v, std::vector<double>* out) {
  std::size_t n = 1;
  for (int i = 0; i < v.rank; ++i) n *= v.dims[i];
  if (v.data == nullptr && n > 0) return false;
  out->resize(n);
  auto copy = [&](const auto* p) {
    for (std::size_t i = 0; i < n; ++i) (*out)[i] = static_cast<double>(p[i]);
  };
  switch (v.class_type) {
    case MAT_C_DOUBLE: copy(static_cast<const double*>(v.data)); return true;
    case MAT_C_SINGLE: copy(static_cast<const float*>(v.data)); return true;
    case MAT_C_INT8: copy(static_cast<const std::int8_t*>(v.data)); return true;
    case MAT_C_UINT8: copy(static_cast<const std::uint8_t*>(v.data)); return true;
    case MAT_C_INT16: copy(static_cast<const std::int16_t*>(v.data)); return true;
    case MAT_C_UINT16: copy(static_cast<const std::uint16_t*>(v.data)); return true;
    case MAT_C_INT32: copy(static_cast<const std::int32_t*>(v.data)); return true;
    case MAT_C_UINT32: copy(static_cast<const std::uint32_t*>(v.data)); return true;
    case MAT_C_INT64: copy(static_cast<const std::int64_t*>(v.data)); return true;
    case MAT_C_UINT64: copy(static_cast<const std::uint64_t*>(v.data)); return true;
    default: return false;
  }
}

struct Candidate {
  std::string name;
  std::vector<double> values;
};

// The columns a variable gives (see the header), or why it gives none.
void collect(const matvar_t& v, const std::string& name, int depth, std::vector<Candidate>& out,
             std::vector<std::string>& unusable) {
  if (v.class_type == MAT_C_STRUCT) {
    std::size_t n = 1;
    for (int i = 0; i < v.rank; ++i) n *= v.dims[i];
    if (n != 1) {
      unusable.push_back(fmt::format("`{}` (an array of {} structs)", name, n));
      return;
    }
    if (depth >= 8) {
      unusable.push_back(fmt::format("`{}` (structs nested deeper than 8)", name));
      return;
    }
    const unsigned fields = matio().number_of_fields(const_cast<matvar_t*>(&v));
    char* const* names = matio().field_names(&v);
    for (unsigned f = 0; f < fields; ++f) {
      const matvar_t* fv = matio().field_by_index(const_cast<matvar_t*>(&v), f, 0);
      const std::string fname = name + "." + (names && names[f] ? names[f] : fmt::format("field{}", f + 1));
      if (fv) collect(*fv, fname, depth + 1, out, unusable);
    }
    return;
  }
  if (v.isComplex) return unusable.push_back(fmt::format("`{}` (complex)", name));
  if (v.class_type == MAT_C_SPARSE) return unusable.push_back(fmt::format("`{}` (sparse)", name));
  if (v.class_type == MAT_C_CHAR) return unusable.push_back(fmt::format("`{}` (text)", name));
  if (v.class_type == MAT_C_CELL) return unusable.push_back(fmt::format("`{}` (a cell array)", name));
  if (v.rank != 2) return unusable.push_back(fmt::format("`{}` ({} dimensions)", name, v.rank));
  std::vector<double> x;
  if (!numbers_of(v, &x)) return unusable.push_back(fmt::format("`{}` (not numeric)", name));
  const std::size_t rows = v.dims[0], cols = v.dims[1];
  if (rows * cols <= 1) return unusable.push_back(fmt::format("`{}` (a scalar)", name));
  if (rows == 1 || cols == 1) {
    out.push_back({name, std::move(x)});
    return;
  }
  for (std::size_t c = 0; c < cols; ++c)
    out.push_back({fmt::format("{}:{}", name, c + 1),
                   std::vector<double>(x.begin() + static_cast<std::ptrdiff_t>(c * rows),
                                       x.begin() + static_cast<std::ptrdiff_t>((c + 1) * rows))});
}

}  // namespace

bool is_mat_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char head[116] = {};
  f.read(head, sizeof head);
  const std::string h(head, static_cast<std::size_t>(f.gcount()));
  if (h.rfind("MATLAB ", 0) == 0 && h.find("MAT-file") != std::string::npos) return true;
  return false;
}

model::LogTable read_log_mat(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path, 0, fmt::format("cannot read: {}", ec.message()));
  if (size > kMaxCsvBytes)
    throw InputError(path, 0, fmt::format("{} bytes: a log file is read whole, up to {} bytes", size, kMaxCsvBytes));
  const std::lock_guard<std::mutex> lock(g_matio_mutex);
  const Matio& lib = matio();
  if (!lib.error.empty()) throw InputError(path, 0, fmt::format("a MAT-file cannot be read here: {}", lib.error));
  lib.log_init("loopsmith", matio_log);
  g_matio_message.clear();
  MatFile file;
  file.mat = lib.open(path.c_str(), MAT_ACC_RDONLY);
  if (!file.mat)
    throw InputError(path, 0,
                     fmt::format("not a MAT-file that can be read{}", g_matio_message.empty() ? "" : ": " + g_matio_message));
  std::vector<Candidate> cands;
  std::vector<std::string> unusable;
  while (true) {
    g_matio_message.clear();
    Var v(lib.read_next(file.mat));
    if (!v) {
      if (!g_matio_message.empty())
        throw InputError(path, 0, fmt::format("a variable cannot be read: {}", g_matio_message));
      break;
    }
    const std::string name = v->name ? v->name : "";
    if (name.empty()) continue;
    collect(*v, name, 0, cands, unusable);
  }
  if (cands.empty())
    throw InputError(path, 0,
                     fmt::format("no numeric vector or matrix to read as a column{}",
                                 unusable.empty() ? "" : "; the file holds " + fmt::format("{}", fmt::join(unusable, ", "))));
  // The rows: the length most columns share, the longest on a tie.
  std::map<std::size_t, int> lengths;
  for (const auto& c : cands) ++lengths[c.values.size()];
  std::size_t rows = 0;
  int most = 0;
  for (const auto& [len, count] : lengths)
    if (count >= most) most = count, rows = len;
  model::LogTable t;
  t.source = path;
  t.header_line = 0;
  for (auto& c : cands) {
    if (c.values.size() != rows) {
      unusable.push_back(fmt::format("`{}` ({} samples, where the log has {})", c.name, c.values.size(), rows));
      continue;
    }
    for (std::size_t k = 0; k < rows; ++k)
      if (!std::isfinite(c.values[k]))
        throw InputError(path, static_cast<int>(k + 1),
                         fmt::format("variable `{}` holds {} at sample {}: a log holds finite numbers", c.name,
                                     c.values[k], k + 1));
    t.names.push_back(c.name);
    t.columns.push_back(std::move(c.values));
  }
  t.lines.resize(rows);
  for (std::size_t k = 0; k < rows; ++k) t.lines[k] = static_cast<int>(k + 1);
  t.unusable = std::move(unusable);
  return t;
}

model::LogTable read_log(const std::string& path) { return is_mat_file(path) ? read_log_mat(path) : read_log_csv(path); }

}  // namespace loopsmith::io
