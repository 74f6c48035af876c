#include "plugin/robot/sincos.h"

namespace rapr::robot::sincos_detail {
#if defined(__SSE2__)
#define RAPR_SINCOS_PAIR(v) {v, v}
alignas(16) const double kPair[kPairs][2] = {
    RAPR_SINCOS_PAIR(kTwoOverPi), RAPR_SINCOS_PAIR(kShift),  RAPR_SINCOS_PAIR(kPio2Hi),
    RAPR_SINCOS_PAIR(kPio2Mid),   RAPR_SINCOS_PAIR(kPio2Lo), RAPR_SINCOS_PAIR(0.5),
    RAPR_SINCOS_PAIR(1.0),        RAPR_SINCOS_PAIR(kLimit),  RAPR_SINCOS_PAIR(S1),
    RAPR_SINCOS_PAIR(S2),         RAPR_SINCOS_PAIR(S3),      RAPR_SINCOS_PAIR(S4),
    RAPR_SINCOS_PAIR(S5),         RAPR_SINCOS_PAIR(S6),      RAPR_SINCOS_PAIR(S7),
    RAPR_SINCOS_PAIR(S8),         RAPR_SINCOS_PAIR(C1),      RAPR_SINCOS_PAIR(C2),
    RAPR_SINCOS_PAIR(C3),         RAPR_SINCOS_PAIR(C4),      RAPR_SINCOS_PAIR(C5),
    RAPR_SINCOS_PAIR(C6),         RAPR_SINCOS_PAIR(C7),      RAPR_SINCOS_PAIR(C8)};
#undef RAPR_SINCOS_PAIR
#endif
}  // namespace rapr::robot::sincos_detail
