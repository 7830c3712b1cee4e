#include "loopsmith/io/frf_csv.hpp"

#include <cmath>
#include <complex>
#include <fmt/format.h>
#include <numbers>
#include <string_view>

#include "loopsmith/error.hpp"

namespace loopsmith::io {

std::string format_frf_csv(const model::FrequencyResponse& f) {
  std::string out = fmt::format("# loopsmith frequency response of {}\n# method = {}\n# sample_rate_hz = {:.17g}\n",
                                f.source, f.method, f.sample_rate_hz);
  if (f.output_quantum > 0.0) out += fmt::format("# output_quantum = {:.17g}\n", f.output_quantum);
  // The distortion columns where every point has them (a stepped sine whose steps all have a
  // harmonic to measure).
  bool distortion = f.distortion_db.size() == f.w_rad_s.size() && f.noise_db.size() == f.w_rad_s.size() &&
                    f.distortion_floor_db.size() == f.w_rad_s.size();
  for (std::size_t i = 0; distortion && i < f.w_rad_s.size(); ++i)
    distortion = std::isfinite(f.noise_db[i]) && std::isfinite(f.distortion_db[i]) && std::isfinite(f.distortion_floor_db[i]);
  const bool levels = f.level.size() == f.w_rad_s.size() && !f.level.empty();
  out += "w_rad_s,mag_db,phase_deg,coherence,re,im,log_stddev";
  out += distortion ? ",noise_db,distortion_db,distortion_floor_db" : "";
  out += levels ? ",level\n" : "\n";
  double prev = 0.0;
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
    double ph = std::arg(f.h[i]) * 180.0 / std::numbers::pi;
    if (i > 0) ph += 360.0 * std::round((prev - ph) / 360.0);
    prev = ph;
    out += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.6g}", f.w_rad_s[i],
                       20.0 * std::log10(std::abs(f.h[i])), ph, f.coherence[i], f.h[i].real(), f.h[i].imag(),
                       f.log_stddev.empty() ? 0.0 : f.log_stddev[i]);
    if (distortion) out += fmt::format(",{:.4f},{:.4f},{:.4f}", f.noise_db[i], f.distortion_db[i], f.distortion_floor_db[i]);
    out += levels ? fmt::format(",{:.6g}\n", f.level[i]) : "\n";
  }
  return out;
}

bool is_frf_table(const model::LogTable& table, const std::string& input_column) {
  return table.find("w_rad_s") && table.find("re") && table.find("im") && !table.find(input_column);
}

model::FrequencyResponse parse_frf_csv(const model::LogTable& table, const std::string& text) {
  model::FrequencyResponse f;
  f.source = table.source;
  const auto& w = table.get("w_rad_s", "");
  const auto& re = table.get("re", "");
  const auto& im = table.get("im", "");
  const auto* coh = table.find("coherence");
  const auto* sd = table.find("log_stddev");
  const auto* level = table.find("level");
  // The distortion columns come together or not at all.
  const auto* noise = table.find("noise_db");
  const auto* dist = table.find("distortion_db");
  const auto* floor = table.find("distortion_floor_db");
  if ((noise || dist || floor) && !(noise && dist && floor))
    throw InputError(table.source, table.header_line,
                     "noise_db, distortion_db and distortion_floor_db come together: one is missing");
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (!(w[i] > 0.0)) throw InputError(table.source, table.lines[i], fmt::format("frequency {} must be positive", w[i]));
    // Increasing; with a level column (sweeps at several levels), a frequency may repeat.
    if (i > 0 && !(w[i] > w[i - 1]) && !(level && w[i] == w[i - 1]))
      throw InputError(table.source, table.lines[i],
                       level ? "frequencies must not decrease (sweeps at several levels)" : "frequencies must increase");
    if (level) {
      if (!((*level)[i] > 0.0)) throw InputError(table.source, table.lines[i], fmt::format("level {} must be positive", (*level)[i]));
      f.level.push_back((*level)[i]);
    }
    if (re[i] == 0.0 && im[i] == 0.0) throw InputError(table.source, table.lines[i], "zero response");
    f.w_rad_s.push_back(w[i]);
    f.h.emplace_back(re[i], im[i]);
    const double c = coh ? (*coh)[i] : 1.0;
    if (!(c >= 0.0 && c <= 1.0)) throw InputError(table.source, table.lines[i], fmt::format("coherence {} is not in [0, 1]", c));
    f.coherence.push_back(c);
    if (sd) {
      if (!((*sd)[i] > 0.0))
        throw InputError(table.source, table.lines[i], fmt::format("log_stddev {} must be positive", (*sd)[i]));
      f.log_stddev.push_back((*sd)[i]);
    }
    if (noise) {
      f.noise_db.push_back((*noise)[i]);
      f.distortion_db.push_back((*dist)[i]);
      f.distortion_floor_db.push_back((*floor)[i]);
    }
  }
  // Comments: `# key = value`.
  std::size_t pos = 0;
  int line = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view l(text.data() + pos, end - pos);
    ++line;
    pos = end + 1;
    if (l.empty() || l[0] != '#') continue;
    const auto eq = l.find('=');
    if (eq == std::string_view::npos) continue;
    auto trim = [](std::string_view v) {
      while (!v.empty() && (v.front() == ' ' || v.front() == '#')) v.remove_prefix(1);
      while (!v.empty() && (v.back() == ' ' || v.back() == '\r')) v.remove_suffix(1);
      return v;
    };
    const auto key = trim(l.substr(0, eq));
    const auto val = trim(l.substr(eq + 1));
    // A comment's number: finite, not negative, the whole value.
    auto number = [&](const char* what) {
      try {
        std::size_t used = 0;
        const double v = std::stod(std::string(val), &used);
        if (used != val.size() || !(v >= 0.0) || !std::isfinite(v)) throw std::invalid_argument("");
        return v;
      } catch (const std::exception&) {
        throw InputError(table.source, line, fmt::format("{} `{}` is not {}", key, val, what));
      }
    };
    if (key == "sample_rate_hz") {
      f.sample_rate_hz = number("a rate in Hz");
    } else if (key == "method") {
      f.method = std::string(val);
    } else if (key == "output_quantum") {
      f.output_quantum = number("an angle in rad");
    }
  }
  if (f.w_rad_s.size() < 3) throw InputError(table.source, 0, "a frequency response needs at least 3 points");
  check_below_nyquist(f, table);
  return f;
}

void check_below_nyquist(const model::FrequencyResponse& f, const model::LogTable& table) {
  // A sampled response says nothing at or above the Nyquist frequency (it folds back there).
  if (f.sample_rate_hz > 0.0)
    for (std::size_t i = 0; i < f.w_rad_s.size(); ++i)
      if (!(f.w_rad_s[i] < std::numbers::pi * f.sample_rate_hz))
        throw InputError(table.source, table.lines[i],
                         fmt::format("frequency {:g} rad/s is at or above the Nyquist frequency {:g} rad/s of the "
                                     "{:g} Hz sampling",
                                     f.w_rad_s[i], std::numbers::pi * f.sample_rate_hz, f.sample_rate_hz));
}

void FrfColumns::validate() const {
  if (frequency.empty() || magnitude.empty() || phase.empty())
    throw UsageError("an analyser's frequency response needs its frequency, magnitude and phase columns named "
                     "(`FrfColumns::frequency`, `FrfColumns::magnitude`, `FrfColumns::phase`)");
  if (frequency_unit != "Hz" && frequency_unit != "rad/s")
    throw UsageError(fmt::format("`FrfColumns::frequency_unit` {:?}: give Hz or rad/s", frequency_unit));
  if (magnitude_unit != "dB" && magnitude_unit != "linear")
    throw UsageError(fmt::format("`FrfColumns::magnitude_unit` {:?}: give dB or linear", magnitude_unit));
  if (phase_unit != "deg" && phase_unit != "rad")
    throw UsageError(fmt::format("`FrfColumns::phase_unit` {:?}: give deg or rad", phase_unit));
}

model::FrequencyResponse parse_named_frf(const model::LogTable& table, const FrfColumns& c) {
  c.validate();
  model::FrequencyResponse f;
  f.source = table.source;
  f.method = "external";
  const auto& fq = table.get(c.frequency, "choose another with `FrfColumns::frequency`");
  const auto& mag = table.get(c.magnitude, "choose another with `FrfColumns::magnitude`");
  const auto& ph = table.get(c.phase, "choose another with `FrfColumns::phase`");
  const auto* coh = c.coherence.empty() ? nullptr : &table.get(c.coherence, "choose another with `FrfColumns::coherence`");
  const double to_rad_s = c.frequency_unit == "Hz" ? 2.0 * std::numbers::pi : 1.0;
  const double to_rad = c.phase_unit == "deg" ? std::numbers::pi / 180.0 : 1.0;
  for (std::size_t i = 0; i < fq.size(); ++i) {
    const int line = table.lines[i];
    const double w = fq[i] * to_rad_s;
    if (!(w > 0.0) || !std::isfinite(w)) throw InputError(table.source, line, fmt::format("frequency {} must be positive", fq[i]));
    if (i > 0 && !(w > f.w_rad_s.back())) throw InputError(table.source, line, "frequencies must increase");
    const double m = c.magnitude_unit == "dB" ? std::pow(10.0, mag[i] / 20.0) : mag[i];
    if (!(m > 0.0) || !std::isfinite(m))
      throw InputError(table.source, line,
                       fmt::format("magnitude {} {} is not a positive finite gain", mag[i], c.magnitude_unit));
    if (!std::isfinite(ph[i])) throw InputError(table.source, line, fmt::format("phase {} is not finite", ph[i]));
    const double g = coh ? (*coh)[i] : 1.0;
    if (!(g >= 0.0 && g <= 1.0)) throw InputError(table.source, line, fmt::format("coherence {} is not in [0, 1]", g));
    f.w_rad_s.push_back(w);
    f.h.push_back(std::polar(m, ph[i] * to_rad));
    f.coherence.push_back(g);
  }
  if (f.w_rad_s.size() < 3) throw InputError(table.source, 0, "a frequency response needs at least 3 points");
  return f;
}

}  // namespace loopsmith::io
