// Boundary samples on the surface of a rigid body (Akinci et al. 2012), in body-local coordinates.
//
// The samples lie `inset` inside the surface (the same calibrated Akinci offset as the static walls,
// fluid/boundary.h: akinciWallOffset), so that fluid resting against the body starts at ρ0 and the body
// displaces exactly its own volume: a buoyant box then floats at the draft Archimedes predicts. A mesh
// is inset by moving each vertex along the offset that puts it `inset` behind every face around it
// (least squares over the face planes: exact at box corners and edges), then sampled as vertices, edges
// at spacing ≤ d and a hexagonal lattice of spacing d inside each face, keeping d/2 clear of the edges.
// Akinci's ψ evens out the remaining irregularity. Thin parts (thinner than 2 inset) need inset 0.
#pragma once

#include "coupling/mesh.h"

#include <unordered_map>
#include <vector>

namespace swirl {

// Points in a uniform hash of cubic cells, for "is any point within r?" queries while sampling and at
// scene load (not in a step: the cells are an unordered_map of vectors).
class PointHash {
public:
    explicit PointHash(double cell = 1) : cell_(cell) {}
    void insert(const Vec3d& p);
    bool anyWithin(const Vec3d& p, double radius) const;

private:
    double cell_;
    std::vector<Vec3d> points_;
    std::unordered_map<long long, std::vector<int>> cells_;
};

// Samples of a closed triangle mesh's surface, moved `inset` (m) inwards, at spacing ≤ `spacing` (m).
std::vector<Vec3d> sampleMeshSurface(const TriangleMesh& mesh, double spacing, double inset);

// The mesh with every vertex moved `inset` inwards (see above); its topology is unchanged.
TriangleMesh insetMesh(const TriangleMesh& mesh, double inset);

// A sphere of `radius` − inset: a Fibonacci lattice, as even as a sphere allows.
std::vector<Vec3d> sampleSphereSurface(double radius, double spacing, double inset);
// 2D: a circle of `radius` − inset in the z = 0 plane.
std::vector<Vec3d> sampleCircleOutline(double radius, double spacing, double inset);

}  // namespace swirl
