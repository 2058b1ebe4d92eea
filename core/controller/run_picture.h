#pragma once
// The picture of a navigation run (like the paper's Fig. 4 and 8): the traversable map
// (white free, black untraversable, grey unknown), the world's primitives outlined, the RRT
// trees of the plans (start tree blue, goal tree orange), every global path (the first thick
// green, replans thinner), the driven trajectory of the truth (red) against the AMCL estimate
// (dashed blue), where the safety supervisor stopped the robot, collisions, start and goals,
// and a legend with the run's figures. Not real-time safe.

#include <string>

#include "core/common/expected.h"
#include "core/controller/map_bundle.h"
#include "core/controller/nav_run.h"
#include "drivers/sim/task.h"

namespace incline::core::controller {

Expected<void> write_run_picture(const std::string& path, const drivers::sim::Task& task,
                                 const MapBundle& maps, const NavRunResult& result);

}  // namespace incline::core::controller
