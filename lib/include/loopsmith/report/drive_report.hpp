// What `qft-drive` prints and writes: the drive-peak table and JSON, the Fig. 10 chart of
// |Gc/(1+Gc P)| theta_max against frequency, and the QFT chart (templates, bounds, nominal loop).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/analysis/qft.hpp"

namespace loopsmith::report {

/// groups: the plant set's operating conditions; when there are any, each group's largest drive
/// peak follows ("conditions" in JSON: [{"condition", "value", "plants", "peak_counts": {"worst",
/// "plant"}, "all_pass"}]).
std::string drive_table(const analysis::DriveResult& r, const analysis::DriveUncertaintyResult* intervals = nullptr,
                        const std::vector<model::ConditionGroup>& groups = {});
std::string qft_table(const analysis::QftResult& q);
std::string drive_json(const analysis::DriveResult& r, const analysis::QftResult* q,
                       const analysis::DriveUncertaintyResult* intervals = nullptr,
                       const std::vector<model::ConditionGroup>& groups = {});
/// "Drive signal bound: |Gc/(1+Gc P)| x 5 deg, 120 Hz"
std::string drive_chart_title(const analysis::DriveResult& r);
/// Needs DriveOptions::curves.
std::string drive_svg(const analysis::DriveResult& r, const std::string& title);
/// Templates, bounds and the nominal loop (its curve from nominal_curve: phase, gain in dB).
std::string qft_svg(const analysis::QftResult& q, const std::vector<std::pair<double, double>>& nominal_curve,
                    const std::string& title);

}  // namespace loopsmith::report
