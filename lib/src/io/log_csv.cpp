#include "loopsmith/io/log_csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <thread>
#ifdef __linux__
#include <sys/mman.h>
#endif
#include <cstdint>
#include <fast_float/fast_float.h>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"

namespace loopsmith::io {

namespace {

// Data rows from p to stop (whole lines), the first on line first_line: each field is read where
// it starts, without first looking for the line's end.
void parse_rows(const char* p, const char* const stop, int line, const std::string& source,
                const std::vector<std::string>& names, std::vector<std::vector<double>>& columns, std::vector<int>& lines) {
  const std::size_t ncol = names.size();
  std::vector<double>* cols = columns.data();
  --line;
  while (p < stop) {
    ++line;
    const char* const start = p;
    if (*p == '#' || *p == '\n' || *p == '\r') {  // comment or blank line
      const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(stop - p));
      p = nl ? static_cast<const char*>(nl) + 1 : stop;
      continue;
    }
    for (std::size_t c = 0; c < ncol; ++c) {
      while (p < stop && *p == ' ') ++p;
      double v = 0.0;
      const auto r = fast_float::from_chars(p, stop, v);
      if (r.ec != std::errc() || (r.ptr < stop && *r.ptr != ',' && *r.ptr != ' ' && *r.ptr != '\n' && *r.ptr != '\r'))
        throw InputError(source, line,
                         fmt::format("column {} (`{}`), character {}: not a number", c + 1, names[c], p - start + 1));
      if (!std::isfinite(v))
        throw InputError(source, line, fmt::format("column {} (`{}`): {} is not finite", c + 1, names[c], v));
      cols[c].push_back(v);
      p = r.ptr;
      while (p < stop && *p == ' ') ++p;
      if (c + 1 < ncol) {
        if (p >= stop || *p != ',') throw InputError(source, line, fmt::format("{} fields, the header has {}", c + 1, ncol));
        ++p;
      }
    }
    if (p < stop && *p == '\r') ++p;
    if (p < stop && *p != '\n') throw InputError(source, line, fmt::format("more fields than the header's {}", ncol));
    ++p;
    lines.push_back(line);
  }
}

// Asks the kernel to back a large, still untouched buffer with huge pages: a 3.6-million-row log
// touches some 100 MB, and a page fault every 4 kB costs more than parsing the numbers in it.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
#ifdef __linux__
  constexpr std::uintptr_t kHuge = 2u << 20;
  const auto a = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t lo = (a + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t hi = (a + n * sizeof(T)) & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
}

struct Chunk {
  const char* begin = nullptr;
  const char* end = nullptr;
  int first_line = 0;
  std::vector<std::vector<double>> columns;
  std::vector<int> lines;
  std::exception_ptr error;
};

}  // namespace

model::LogTable parse_log_csv(std::string_view text, const std::string& source) {
  model::LogTable t;
  t.source = source;
  // A UTF-8 byte-order mark (spreadsheets write one) is skipped, as the TOML reader skips it.
  std::size_t pos = text.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;
  int line = 0;
  while (pos < text.size() && t.names.empty()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    if (l.empty() || l.front() == '#') continue;
    t.header_line = line;
    std::size_t a = 0;
    while (a <= l.size()) {
      std::size_t b = l.find(',', a);
      if (b == std::string_view::npos) b = l.size();
      std::string name(l.substr(a, b - a));
      while (!name.empty() && name.front() == ' ') name.erase(0, 1);
      while (!name.empty() && name.back() == ' ') name.pop_back();
      if (name.empty()) throw InputError(source, line, fmt::format("column {} of the header has no name", t.names.size() + 1));
      t.names.push_back(name);
      a = b + 1;
    }
    // Columns are read by name, never by position: a file without a header (its first row
    // numbers) is refused rather than having its first row taken for names.
    const bool all_numbers = std::all_of(t.names.begin(), t.names.end(), [](const std::string& n) {
      double v = 0.0;
      const auto r = fast_float::from_chars(n.data(), n.data() + n.size(), v);
      return r.ec == std::errc() && r.ptr == n.data() + n.size();
    });
    if (all_numbers)
      throw InputError(source, line, "the first row is numbers: a header row of column names is needed (e.g. t,u,y)");
    // A repeated name would leave which column is read to the order of a search.
    for (std::size_t j = 0; j < t.names.size(); ++j)
      for (std::size_t k = 0; k < j; ++k)
        if (t.names[k] == t.names[j])
          throw InputError(source, line, fmt::format("column {} of the header, `{}`, repeats column {}", j + 1,
                                                     t.names[j], k + 1));
  }
  if (t.names.empty()) throw InputError(source, 0, "empty log: no header row");
  t.columns.resize(t.names.size());
  const char* const data = text.data() + std::min(pos, text.size());
  const char* const stop = text.data() + text.size();

  // A long log is cut at line ends into one chunk a core, parsed in parallel and joined in
  // order; the first error in file order is the one reported.
  const auto bytes = static_cast<std::size_t>(stop - data);
  const unsigned cores = std::max(1u, std::min(4u, std::thread::hardware_concurrency()));
  const unsigned parts = bytes > (8u << 20) ? cores : 1u;
  std::vector<Chunk> chunks(parts);
  const char* b = data;
  int first = line + 1;
  for (unsigned i = 0; i < parts; ++i) {
    const char* e = i + 1 == parts ? stop : data + bytes * (i + 1) / parts;
    if (e < b) e = b;
    if (e < stop) {
      const void* nl = std::memchr(e, '\n', static_cast<std::size_t>(stop - e));
      e = nl ? static_cast<const char*>(nl) + 1 : stop;
    }
    auto& c = chunks[i];
    c.begin = b;
    c.end = e;
    c.first_line = first;
    c.columns.resize(t.names.size());
    // At most one row a line: reserving spares the reallocations.
    const auto nl_count = static_cast<std::size_t>(std::count(b, e, '\n')) + 1;
    for (auto& col : c.columns) reserve_huge(col, nl_count);
    reserve_huge(c.lines, nl_count);
    first += static_cast<int>(nl_count - 1);
    b = e;
  }
  auto work = [&](Chunk& c) {
    try {
      parse_rows(c.begin, c.end, c.first_line, source, t.names, c.columns, c.lines);
    } catch (...) {
      c.error = std::current_exception();
    }
  };
  if (parts == 1) {
    work(chunks[0]);
  } else {
    std::vector<std::thread> threads;
    for (unsigned i = 1; i < parts; ++i) threads.emplace_back(work, std::ref(chunks[i]));
    work(chunks[0]);
    for (auto& th : threads) th.join();
  }
  for (auto& c : chunks)
    if (c.error) std::rethrow_exception(c.error);
  if (parts == 1) {
    t.columns = std::move(chunks[0].columns);
    t.lines = std::move(chunks[0].lines);
  } else {
    std::size_t rows = 0;
    for (const auto& c : chunks) rows += c.lines.size();
    for (std::size_t k = 0; k < t.columns.size(); ++k) {
      reserve_huge(t.columns[k], rows);
      for (const auto& c : chunks) t.columns[k].insert(t.columns[k].end(), c.columns[k].begin(), c.columns[k].end());
    }
    reserve_huge(t.lines, rows);
    for (const auto& c : chunks) t.lines.insert(t.lines.end(), c.lines.begin(), c.lines.end());
  }
  if (t.lines.empty()) throw InputError(source, 0, "the log has a header but no rows");
  return t;
}

model::LogTable read_log_csv(const std::string& path) { return parse_log_csv(read_file(path, kMaxCsvBytes), path); }

namespace {

void check_time(const std::vector<double>& t, const model::LogTable& log, const std::string& name) {
  std::vector<double> dt(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k) {
    dt[k - 1] = t[k] - t[k - 1];
    if (!(dt[k - 1] > 0.0))
      throw InputError(log.source, log.lines[k],
                       fmt::format("time `{}` does not increase: {} after {}", name, t[k], t[k - 1]));
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double T = sorted[sorted.size() / 2];
  for (std::size_t k = 0; k < dt.size(); ++k)
    if (std::abs(dt[k] - T) > 0.05 * T)
      throw InputError(log.source, log.lines[k + 1],
                       fmt::format("sampling is not uniform: step {:.6g} s here, the log's step is {:.6g} s", dt[k], T));
}

}  // namespace

double check_uniform_time(const model::LogTable& log, const std::string& time) {
  const auto& t = log.get(time, "choose another with `LogColumns::time`");
  if (t.size() < 2) throw InputError(log.source, 0, "fewer than two rows");
  check_time(t, log, time);
  return (t.back() - t.front()) / static_cast<double>(t.size() - 1);
}

model::Signals load_signals(const model::LogTable& log, const model::LogColumns& cols, double dac_limit) {
  model::Signals s;
  s.source = log.source;
  s.t = log.get(cols.time, "choose another with `LogColumns::time`");
  s.u = log.get(cols.input, "choose another with `LogColumns::input`");
  s.y = log.get(cols.output, "choose another with `LogColumns::output`");
  if (const auto* r = log.find(cols.reference)) s.r = *r;
  if (const auto* w = log.find(cols.step_frequency)) s.w_step = *w;
  if (s.t.size() < 64)
    throw InputError(log.source, 0, fmt::format("the log is too short: {} rows, at least 64 are needed", s.t.size()));
  check_time(s.t, log, cols.time);
  s.sample_time_s = (s.t.back() - s.t.front()) / static_cast<double>(s.t.size() - 1);
  // Times printed with a few digits make the mean step a hair off a round rate: snap the rate
  // to 1 mHz when it is within 1e-6 of it.
  const double fs = 1.0 / s.sample_time_s, snapped = std::round(fs * 1000.0) / 1000.0;
  if (std::abs(fs - snapped) <= 1e-6 * fs) s.sample_time_s = 1.0 / snapped;
  const auto& x = s.closed_loop() ? s.r : s.u;
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  if (*lo == *hi)
    throw InputError(log.source, 0,
                     fmt::format("no excitation: column `{}` is constant ({})",
                                 s.closed_loop() ? cols.reference : cols.input, *lo));
  // A position that never moves has no response to measure: refused here, before it becomes a
  // gain of -inf dB and a phase of NaN in the frequency response.
  if (const auto [ylo, yhi] = std::minmax_element(s.y.begin(), s.y.end()); *ylo == *yhi)
    throw InputError(log.source, 0, fmt::format("no motion: column `{}` is constant ({})", cols.output, *ylo));
  std::size_t clipped = 0;
  for (const double u : s.u)
    if (std::abs(u) >= dac_limit) ++clipped;
  s.clipped_fraction = static_cast<double>(clipped) / static_cast<double>(s.u.size());
  return s;
}

}  // namespace loopsmith::io
