#pragma once
// Map pre-processing (the paper's section 4.2): drivability grid -> polygons with holes.
//
// Steps: drop obstacle specks, intersect the governing boundary, dilate obstacles by the robot
// radius (so the polygons are the robot centre's configuration space), remove slivers and
// diagonal pinch points, trace borders (Suzuki-Abe, cv::findContours), simplify each border with
// Ramer-Douglas-Peucker (cv::approxPolyDP), convert to metres and envelope small reflex
// structures (envelope.hpp; on by default, a bounded loss of free area). Every returned polygon
// passes IsValid(): simple rings, holes strictly inside and pairwise disjoint; if a simplification
// would break that, the tolerance is reduced for that component, and as a last resort the
// component is eroded by one more cell.
//
// Pure function of its inputs: no I/O.

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "planning/polygons/polygon.hpp"

namespace forager::planning {

// A drivability grid. Cell (row r, column c) covers
//   x in origin_m.x() + [c, c + 1) * resolution_m,  y in origin_m.y() + [r, r + 1) * resolution_m,
// i.e. row 0 is the lowest y, as in nav_msgs/OccupancyGrid. (An image read from a map_server
// PGM has row 0 at the top; GridFromMapServerImage() flips it.)
struct OccupancyGrid {
    cv::Mat free;  // CV_8UC1: nonzero = drivable; zero = obstacle or unknown
    double resolution_m = 0.05;
    Point origin_m{0.0, 0.0};

    Point CellCentre(double row, double col) const {
        return origin_m + resolution_m * Point(col + 0.5, row + 0.5);
    }
};

// ROS map_server semantics (image as read from disk, row 0 at the top, 8-bit grey):
// occupancy p = (255 - v) / 255 (or v / 255 with negate); free when p < free_thresh. Cells
// that are occupied or unknown are not drivable.
OccupancyGrid GridFromMapServerImage(const cv::Mat& image, double resolution_m,
                                     const Point& origin_m, bool negate = false,
                                     double free_thresh = 0.196);

struct MapPolygonsConfig {
    double robot_radius_m = 0.5;         // obstacles grow by this much
    double simplify_tolerance_m = 0.25;  // RDP: largest orthogonal deviation from the border
    double min_region_area_m2 = 4.0;     // free islands smaller than this are dropped
    double min_obstacle_area_m2 = 0.05;  // obstacle specks smaller than this (before dilation)
                                         // are treated as noise and removed
    double min_passage_width_m = 0.0;    // free features narrower than this (and than 3 cells)
                                         // are opened away
    double envelope_max_loss_m2 = 1.0;   // EnvelopeReflexStructures(): free area each
                                         // envelope may give up to remove NCVs; 0 = off
};

// Free space of the grid, optionally intersected with a governing boundary (metres, any
// orientation), as polygons with holes in the paper's orientation (outer clockwise, holes
// counter-clockwise), one per connected free region, largest first.
std::vector<PolygonWithHoles> FreeSpacePolygons(const OccupancyGrid& grid,
                                                const MapPolygonsConfig& config,
                                                const std::optional<Ring>& boundary = std::nullopt);

// The raster the polygons are traced from: the grid after speck removal, boundary intersection,
// dilation and sliver removal, i.e. the robot centre's free configuration space sampled at the
// grid's cells (same origin and resolution as `grid`). For checking coverage against the free
// space before border tracing, RDP and envelopes.
OccupancyGrid ConfigurationSpace(const OccupancyGrid& grid, const MapPolygonsConfig& config,
                                 const std::optional<Ring>& boundary = std::nullopt);

// Opens the cells the robot's centre has crossed along `trail` (waypoints in the grid's frame)
// in a configuration space: where the robot has been it can drive, whatever the map and the
// inflation say. Inflating single-cell obstacle detections by the robot radius closes gaps the
// robot drove through, and a pocket it stands in then looks sealed off. Steps longer than
// max_step_m (a jump of the map under the trail) are left out.
void OpenDrivenTrail(const std::vector<Point>& trail, double max_step_m, OccupancyGrid* cspace);

// The same pipeline for a map given as polygons (a surveyed field boundary and obstacle
// outlines, metres): rasterised at resolution_m, then as above.
std::vector<PolygonWithHoles> FreeSpacePolygons(const PolygonWithHoles& map, double resolution_m,
                                                const MapPolygonsConfig& config);

// Rasterises a polygon with holes onto a grid: a cell is drivable when its centre is in the free
// space (used for coverage checks and for polygon maps).
OccupancyGrid RasterisePolygon(const PolygonWithHoles& polygon, double resolution_m,
                               double margin_m = 0.0);

}  // namespace forager::planning
