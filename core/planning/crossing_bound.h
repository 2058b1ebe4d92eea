#pragma once
// A lower bound on the length of any collision-free path between two points of a FootprintMap
// (its overlay included), from the obstacle that blocks their straight line: exact, cheap, and
// tight where the landmark bound (length_bound.h) is loose, round a single table, column or
// pane with no landmark behind either end.
//
// Any path from a to b crosses every line perpendicular to a-b between them (its projection
// on a-b runs continuously from a to b). Where that line meets the blocked part of a-b, the
// crossing point lies outside the blocked run of cells around the axis: at least r to one side,
// r the distance along the perpendicular to the first free cell on the nearer side (a closed
// blocked cell holds no point of a free path: the segment checks are exact supercovers). So at
// axis position x the path is at least sqrt(x² + r²) + sqrt((L - x)² + r²) long. The bound is
// the largest of these over a few positions spread over the blocked part, and the straight line.
// Where the axis is blocked all along between the positions (a single obstacle), they count
// together: a path that crosses them all on one side is at least the taut string over their
// run ends (round a table: the arc rather than one chord), and one that changes sides must
// cross the axis beside the obstacle and so cross one position twice, on both sides.
// A theorem, not an estimate: no grid stretch or margin is taken off.

#include "core/planning/footprint_map.h"

namespace incline::core::planning {

inline constexpr int kMaxCrossingSamples = 16;

/// The bound (grid units) for a path from a to b on `map` as it is now (overlay included); the
/// straight line when a-b is free. Stops as soon as the bound reaches `enough` (grid units: the
/// caller needs no more). At most `max_samples` (<= kMaxCrossingSamples) positions along a-b, each
/// walking at most enough / 2 cells to each side. Real-time safe (no allocation, bounded work).
[[nodiscard]] double crossing_bound(const FootprintMap& map, const GridPoint& a, const GridPoint& b,
                                    double enough, int max_samples = 8) noexcept;

}  // namespace incline::core::planning
