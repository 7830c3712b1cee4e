// [MFBS]'s fine-motion experiments (section 5, Tables 1-3) as tasks: joint 3 tracking a 1.5 deg
// and a 0.5 deg triangle at 0.1 Hz, a 1 deg sine at 0.1 Hz with and without a 210 N payload at the
// tool, and a 15 mm radius circle of the tool point at 0.166 rpm made by joints 2 and 3. Errors
// are the true joint angle's (not the resolver's) in degrees, and for the circle the joint-space
// error carried to the tool point, |p(q_d) - p(q)|, in mm.
#pragma once

#include <string>
#include <vector>

namespace loopsmith::sim {

enum class TaskShape { triangle, sine, circle };

struct FineMotionTask {
  std::string name;
  std::string unit;           ///< "deg" (joint 3's error) or "mm" (tool point)
  TaskShape shape = TaskShape::triangle;
  double amplitude = 0.0;     ///< joint 3's peak (triangle, sine) or the circle's radius. Unit: [rad] or [m]
  double frequency_hz = 0.1;  ///< Unit: [Hz]
  double payload_n = 0.0;     ///< weight at the tool point. Unit: [N]
  double duration_s = 20.0;   ///< Unit: [s]
};

/// [MFBS]'s tasks: triangles of 1.5 and 0.5 deg, the sine without and with the 210 N
/// payload (its name contains "payload"), the circle (one revolution, 361 s).
std::vector<FineMotionTask> paper_tasks();

/// The short names of paper_tasks(), in its order: triangle-1.5, triangle-0.5, sine, sine-payload, circle.
const std::vector<std::string>& task_ids();
/// The paper's task of that short name; UsageError listing the names otherwise.
FineMotionTask task_by_id(const std::string& id);

}  // namespace loopsmith::sim
