#include "fluid/boundary.h"

#include "fluid/parallel.h"

#include <cmath>

namespace swirl {

std::vector<Vec3> sampleBoxSurface(const BoxWall& wall, double spacing, int dimension) {
    std::vector<Vec3> out;
    const Vec3d lo = wall.box.min, hi = wall.box.max;
    int n[3];
    double d[3];
    for (int a = 0; a < 3; ++a) {
        n[a] = std::max(1, int(std::ceil((hi[a] - lo[a]) / spacing - 1e-9)));
        d[a] = (hi[a] - lo[a]) / n[a];
    }
    if (dimension == 2) {
        n[2] = 0;
        d[2] = 0;
    }
    auto at = [&](int i, int j, int k) {
        return Vec3(Real(lo[0] + i * d[0]), Real(lo[1] + j * d[1]), Real(dimension == 2 ? 0.0 : lo[2] + k * d[2]));
    };
    for (int i = 0; i <= n[0]; ++i)
        for (int j = 0; j <= n[1]; ++j) {
            const bool sideIJ = i == 0 || i == n[0] || j == 0;
            const bool top = j == n[1];
            if (dimension == 2) {
                // Outline of the rectangle; an open top keeps its two rim points.
                if (sideIJ || (top && (!wall.openTop || i == 0 || i == n[0]))) out.push_back(at(i, j, 0));
                continue;
            }
            for (int k = 0; k <= n[2]; ++k) {
                const bool sideK = k == 0 || k == n[2];
                const bool onSide = sideIJ || sideK;  // on a face other than the top
                if (onSide) {
                    out.push_back(at(i, j, k));
                } else if (top && !wall.openTop) {
                    out.push_back(at(i, j, k));
                }
            }
        }
    return out;
}

void registerBoundaryFields(ParticleStore& store) {
    store.add<Vec3>("x", Vec3::Zero());
    store.add<Vec3>("v", Vec3::Zero());
    store.add<Real>("volume", Real(0));
}

namespace {

// ψ_b = 1 / Σ_k W_bk for one boundary particle (the sum includes b: its sorted copy is at distance 0).
Real boundaryVolume(const Vec3& xb, const CellGrid& grid, const CubicSplineKernel& kernel, int reach) {
    const Real h = kernel.supportRadius(), h2 = h * h;
    Real sum = 0;
    Index rb[CellGrid::kMaxRuns], re[CellGrid::kMaxRuns];
    const int runs = grid.candidateRuns(xb, h, reach, rb, re);
    for (int r = 0; r < runs; ++r)
        for (Index k = rb[r]; k < re[r]; ++k) {
            const Vec3 d = xb - grid.sortedPosition(k);
            if (d.squaredNorm() < h2) sum += kernel.W(d);
        }
    return sum > Real(0) ? Real(1) / sum : Real(0);
}

int searchReach(const CellGrid& grid, const CubicSplineKernel& kernel) {
    return int(std::ceil(double(kernel.supportRadius()) / grid.spec().cellSize - 1e-9));
}

}  // namespace

void computeBoundaryVolumes(ParticleStore& boundary, const CellGrid& grid, const CubicSplineKernel& kernel) {
    const Vec3* x = boundary.get<Vec3>("x").data();
    Real* volume = boundary.get<Real>("volume").data();
    const int reach = searchReach(grid, kernel);
    forEachParticle(boundary.size(), [&](std::size_t b) { volume[b] = boundaryVolume(x[b], grid, kernel, reach); });
}

void computeBoundaryVolumes(ParticleStore& boundary, const CellGrid& grid, const CubicSplineKernel& kernel,
                            const Index* subset, std::size_t count) {
    const Vec3* x = boundary.get<Vec3>("x").data();
    Real* volume = boundary.get<Real>("volume").data();
    const int reach = searchReach(grid, kernel);
    forEachParticle(count, [&](std::size_t k) {
        const Index b = subset[k];
        volume[b] = boundaryVolume(x[b], grid, kernel, reach);
    });
}

}  // namespace swirl
