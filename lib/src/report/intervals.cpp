// The interval sections of the reports (report/intervals.hpp).
#include "report/intervals.hpp"

namespace loopsmith::report::detail {

std::string margin_intervals_table(const analysis::UncertaintyResult& u, std::size_t wname) {
  std::string out = fmt::format("\nintervals, {:g} %: value [first order lo, hi | Monte Carlo lo, hi], {} samples a plant\n",
                                100.0 * u.confidence, u.samples);
  out += fmt::format("{:<{}}  {:<34}  {:<34}  {:<34}  {}\n", "plant", wname, "GM_dB", "PM_deg", "DM_s", "Ms_dB");
  std::string notes;
  for (const auto& l : u.loops) {
    if (!l.uncertain) {
      out += fmt::format("{:<{}}  exact: {}\n", l.name, wname, l.why_not.empty() ? "the plant set gives no uncertainty" : l.why_not);
      continue;
    }
    out += fmt::format("{:<{}}  {:<34}  {:<34}  {:<34}  {}\n", l.name, wname, detail::interval_cell(l.gm_db, "{:.3f}"),
                       detail::interval_cell(l.pm_deg, "{:.3f}"), detail::interval_cell(l.dm_s, "{:.4g}"), detail::interval_cell(l.ms_db, "{:.3f}"));
    for (const auto& e : l.events) notes += fmt::format("  {}: {}: not a smooth interval\n", l.name, e);
    for (const auto* f : {&l.gm_db, &l.pm_deg, &l.dm_s, &l.ms_db})
      if (f->compared && !f->agree)
        notes += fmt::format("  {}: (!) first order and Monte Carlo disagree by more than 10 % of the width: the figure "
                             "is not linear over the uncertainty; checks take the lower bound of the two\n",
                             l.name);
  }
  return out + notes;
}

std::string drive_intervals_table(const analysis::DriveUncertaintyResult& u, std::size_t wname) {
  std::string out;
  out += fmt::format("\ndrive peak, {:g} %: value [first order lo, hi | Monte Carlo lo, hi], {} samples a plant\n",
                     100.0 * u.confidence, u.samples);
  std::string notes;
  for (const auto& d : u.plants) {
    if (!d.uncertain) {
      out += fmt::format("{:<{}}  exact: {}\n", d.name, wname, d.why_not.empty() ? "the plant set gives no uncertainty" : d.why_not);
      continue;
    }
    out += fmt::format("{:<{}}  {}\n", d.name, wname, detail::interval_cell(d.peak_counts, "{:.2f}"));
    for (const auto& e : d.events) notes += fmt::format("  {}: {}: not a smooth interval\n", d.name, e);
    if (d.peak_counts.compared && !d.peak_counts.agree)
      notes += fmt::format("  {}: (!) first order and Monte Carlo disagree by more than 10 % of the width; the check takes "
                           "the higher upper bound\n",
                           d.name);
  }
  out += notes;
  return out;
}

}  // namespace loopsmith::report::detail
