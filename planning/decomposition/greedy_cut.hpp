#pragma once
// Greedy-cut convex decomposition of a polygon with holes (the paper's section 4.3, after
// Vitus et al. 2008).
//
// The free space is cut from its non-convex vertices (NCVs, eq. 15) until every angle of every
// region is at most pi. Matching cuts, which join two NCVs and resolve both, are made first,
// shortest first; every NCV left is then resolved by one single cut to the nearest visible
// point of the current edge set (a matching cut is only taken when it is not much longer than the
// two single cuts it replaces, see GreedyCutConfig). Every cut lies inside its vertices' cones of
// bisection (the cone between the extensions of the two edges at the NCV), so each cut end leaves
// angles of at most pi on both of its sides. The sectors are traced from the union of boundary and
// cut edges by taking, at every vertex, the tightest convex turn.
//
// Finally cuts that separate two sectors whose union is convex are removed (see
// GreedyCutConfig::remove_inessential_cuts).
//
// Result: convex sectors that tile the free space exactly; their number satisfies eq. 16.
// Pure function: no I/O. Cost: O(R^2 E) for R NCVs and E edges in the worst case.

#include <cstddef>
#include <vector>

#include "planning/polygons/polygon.hpp"

namespace forager::planning {

struct GreedyCutConfig {
    // Angles within this of pi count as straight (neither convex nor reflex), so vertices that
    // come out of floating-point cut ends are not mistaken for NCVs.
    double angle_tolerance_rad = 1e-7;
    // A cut that ends this close to an existing vertex ends at that vertex.
    double snap_m = 1e-6;
    // A matching cut replaces two single cuts; it is only made when it is at most this many
    // times as long as those two single cuts together (lengths from the input polygon), so two
    // far-apart NCVs are not joined by a long cut that slices the space into slivers.
    // Infinity: any matching cut, as in the plain greedy algorithm.
    double matching_length_factor = 1.0;
    // After the cuts, remove every cut whose two sectors form a convex union (Hertel and
    // Mehlhorn 1983): the greedy single cuts at a vertex that already has a matching cut, or
    // two cuts from one NCV, often leave one of them inessential. The tiling stays exact and
    // convex with fewer sectors (each sector costs a partly used sweep line and a transit).
    bool remove_inessential_cuts = true;
};

struct Cut {
    int from = -1;  // vertex indices into Decomposition::vertices
    int to = -1;
    bool matching = false;  // true: joins two NCVs and resolves both
};

struct Decomposition {
    std::vector<Point> vertices;            // input vertices, then cut ends on edges
    std::vector<std::vector<int>> sectors;  // vertex indices, clockwise (paper convention)
    std::vector<Cut> cuts;
    std::size_t ncv = 0;    // |V_NCV| of the input (eq. 15)
    std::size_t holes = 0;  // n_H

    Ring SectorRing(std::size_t sector) const;
    // The sector without its straight (collinear) vertices: a strictly convex ring.
    Ring ConvexSectorRing(std::size_t sector, double angle_tolerance_rad = 1e-7) const;
};

// Eq. 15: vertices of the boundary with interior angle > pi and vertices of holes with (hole)
// interior angle < pi, i.e. the reflex vertices of the free space.
std::vector<Point> NonConvexVertices(const PolygonWithHoles& polygon,
                                     double angle_tolerance_rad = 1e-7);

// Eq. 16: n_s in [|V_NCV| / 2 - n_H + 1, |V_NCV| - n_H + 1].
struct SectorBounds {
    double lower = 0.0;
    double upper = 0.0;
};
SectorBounds SectorCountBounds(std::size_t ncv, std::size_t holes);

// The input must be valid (IsValid()); either orientation is accepted.
Decomposition GreedyCutDecompose(const PolygonWithHoles& polygon,
                                 const GreedyCutConfig& config = {});

}  // namespace forager::planning
