// Biquad is header-only for inlining into the loop; this unit keeps the runtime library a
// real archive and checks that the header stands alone.
#include "loopsmith/runtime/biquad.hpp"
