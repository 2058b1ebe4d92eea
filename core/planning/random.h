#pragma once
// The planner's random numbers: the project's seeded generator (core/common/xoshiro.h), so that
// a seed gives the same plan with every compiler and standard library. Real-time safe.

#include "core/common/xoshiro.h"

namespace incline::core::planning {

using Random = core::Xoshiro256;

}  // namespace incline::core::planning
