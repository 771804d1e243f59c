#pragma once
// `forager plan MAP --pitch-m P [--boundary FILE] -o DIR`: the coverage planner of the paper's
// section 4 on a map file, writing DIR/plan.geojson (free space, sectors, cuts, path; metres in
// the map frame), DIR/plan.png (the decomposition and path) and DIR/plan-metrics.json (the
// coverage benchmark's metrics for this map: path, lower bound, Arkin baseline, improvement,
// sectors, NCVs, checked coverage of both paths, planning seconds).
//
// MAP is one of
//  - a ROS map_server YAML (image, resolution, origin, negate, free_thresh) with its image;
//  - a grey-level image (PGM, PNG, ...) read with map_server semantics, --resolution-m given;
//  - a polygon with holes as GeoJSON (Polygon, MultiPolygon, Feature or FeatureCollection; the
//    largest polygon) or WKT (POLYGON / MULTIPOLYGON): a field boundary and obstacle outlines.
//    GeoJSON is longitude/latitude (RFC 7946) unless it says "units": "m" (as our own plan
//    files do) or --coords m; lon/lat is projected to local metres about the first vertex.
// File reading and writing happen here; the planning itself is forager::planning (no I/O).

#include <string>
#include <vector>

namespace forager::mission {

// `args` are the words after "plan". Exit codes: 0 planned and written; 1 map unreadable or
// not plannable (no free space), output not written; 2 bad arguments (usage on stderr).
int PlanCommand(const std::vector<std::string>& args);

// The --help text: the options.
std::string PlanHelp();

}  // namespace forager::mission
