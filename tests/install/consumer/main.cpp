#include <cmath>
#include <cstdio>
#include <loopsmith/lti/margins.hpp>
#include <loopsmith/runtime/servo_comp.hpp>

int main() {
  using namespace loopsmith;
  const auto m = lti::margins(lti::TransferFunction(lti::Polynomial{1.0}, lti::Polynomial{1.0, 2.0, 3.0, 4.0}));
  runtime::ServoCompConfig c;
  c.n_sections = 1;
  c.sections[0] = {2.0, 0.0, 0.0, 0.0, 0.0};
  runtime::ServoComp s(c);
  const double u = s.step(1.0, 0.0).command_counts;
  std::printf("gain margin %.4f dB, command %g\n", m.gain_margin_db, u);
  return std::abs(m.gain_margin_db - 6.0206) < 1e-3 && u == 2.0 ? 0 : 1;
}
