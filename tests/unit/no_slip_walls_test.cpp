// No-slip walls by ghost particles (fluid/wall_ghosts.h, effects.no_slip_walls).
#include "test_util.h"

#include "app/analysis/sampling.h"
#include "fluid/effects/no_slip_walls.h"
#include "fluid/wall_ghosts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

using namespace swirl;

namespace {

// The faces of [0, 1]^d as mirror walls, the top (max y) sliding at `lid`.
std::vector<MirrorWall> unitBoxWalls(int dimension, const Vec3d& lid) {
    std::vector<MirrorWall> w;
    for (int a = 0; a < dimension; ++a) {
        w.push_back({a, 0.0, 1, Vec3d::Zero()});
        w.push_back({a, 1.0, -1, a == 1 ? lid : Vec3d::Zero()});
    }
    return w;
}

struct Ghost {
    Index source;
    Vec3d x, v;
    bool operator<(const Ghost& o) const {
        return std::tie(source, x[0], x[1], x[2]) < std::tie(o.source, o.x[0], o.x[1], o.x[2]);
    }
};

// Brute force: for each particle and each choice, per axis, of no mirror or the mirror across the near
// wall(s) of that axis, the image; its velocity by the rule of fluid/wall_ghosts.h.
std::vector<Ghost> bruteForceGhosts(const std::vector<Vec3>& x, const std::vector<Vec3>& v, const std::vector<MirrorWall>& walls,
                                    double h) {
    std::vector<Ghost> out;
    for (std::size_t i = 0; i < x.size(); ++i) {
        std::vector<int> near;
        bool inside = true;
        for (std::size_t w = 0; w < walls.size(); ++w) {
            const double d = walls[w].side * (double(x[i][walls[w].axis]) - walls[w].position);
            inside &= d > 0;
            if (d > 0 && d < h) near.push_back(int(w));
        }
        if (!inside) continue;  // past a wall plane: no ghosts
        for (unsigned s = 1; s < (1u << near.size()); ++s) {
            Vec3d p = x[i].cast<double>(), sum = Vec3d::Zero();
            int k = 0, axes = 0;
            bool ok = true;
            for (std::size_t b = 0; b < near.size(); ++b)
                if (s & (1u << b)) {
                    const MirrorWall& w = walls[near[b]];
                    ok &= !(axes & (1 << w.axis));
                    axes |= 1 << w.axis;
                    p[w.axis] = 2 * w.position - p[w.axis];
                    sum += w.velocity;
                    ++k;
                }
            if (!ok) continue;
            const Vec3d vi = v[i].cast<double>();
            out.push_back({Index(i), p, k % 2 ? Vec3d((2.0 / k) * sum - vi) : vi});
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

void expectGhostsMatchBruteForce(int dimension, std::size_t n, unsigned seed) {
    const double h = 0.2;  // large against the box, so that many particles sit in corners
    const Vec3d lid(1.0, 0, dimension == 3 ? 0.5 : 0);
    const std::vector<MirrorWall> walls = unitBoxWalls(dimension, lid);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3> x(n), v(n);
    for (std::size_t i = 0; i < n; ++i) {
        // Every 50th particle lies up to h/2 beyond the right wall (escaped through a corner).
        const double xi = i % 50 == 0 ? 1.0 + 0.5 * h * u(rng) : u(rng);
        x[i] = Vec3(Real(xi), Real(u(rng)), dimension == 3 ? Real(u(rng)) : Real(0));
        v[i] = Vec3(Real(u(rng) - 0.5), Real(u(rng) - 0.5), dimension == 3 ? Real(u(rng) - 0.5) : Real(0));
    }
    Aabb box{Vec3d(0, 0, dimension == 3 ? 0 : -h), Vec3d(1, 1, dimension == 3 ? 1 : h)};
    WallGhosts g;
    g.configure(walls, {}, GridSpec::covering(box.expanded(h), h, dimension));
    const CubicSplineKernel kernel(Real(h), dimension);
    g.rebuild(x.data(), n, kernel);

    const std::vector<Ghost> expected = bruteForceGhosts(x, v, walls, h);
    std::vector<Ghost> got;
    for (std::size_t k = 0; k < g.size(); ++k) {
        const Index j = g.sources()[k];
        got.push_back({j, g.positions()[k].cast<double>(), g.velocity(Index(k), v[j]).cast<double>()});
    }
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got.size(), expected.size());
    std::size_t corners = 0;
    for (std::size_t k = 0; k < got.size(); ++k) {
        EXPECT_EQ(got[k].source, expected[k].source);
        EXPECT_LT((got[k].x - expected[k].x).norm(), 1e-6) << "ghost " << k;  // float positions
        EXPECT_LT((got[k].v - expected[k].v).norm(), 1e-6) << "ghost " << k;
        int mirrored = 0;
        for (int a = 0; a < 3; ++a) mirrored += std::abs(got[k].x[a] - double(x[got[k].source][a])) > 1e-9;
        corners += mirrored > 1;
    }
    EXPECT_GT(corners, n / 20);  // the case covers corners (and 3D edges and vertices)

    // ω_g = (I − 2 n nᵀ) ω per mirror: the components along the mirrored axes flip (wall_ghosts.h note).
    const Vec3 w(0.5f, -1.0f, 2.0f);
    for (std::size_t k = 0; k < g.size(); ++k) {
        const Vec3 xs = x[g.sources()[k]], xg = g.positions()[k];
        Vec3 expectedW = w;
        for (int a = 0; a < 3; ++a)
            if (std::abs(xg[a] - xs[a]) > Real(1e-6)) expectedW[a] = -w[a];
        EXPECT_EQ(g.microrotation(Index(k), w), expectedW) << "ghost " << k;
    }

    // The neighbor lists hold exactly the ghosts within h of each fluid particle.
    const NeighborList& nl = g.neighbors();
    for (std::size_t i = 0; i < n; ++i) {
        std::vector<Index> brute;
        for (std::size_t k = 0; k < g.size(); ++k)
            if ((x[i] - g.positions()[k]).squaredNorm() < Real(h * h)) brute.push_back(Index(k));
        std::vector<Index> listed(nl.begin(i), nl.end(i));
        std::sort(listed.begin(), listed.end());
        EXPECT_EQ(listed, brute) << "particle " << i;
    }
}

}  // namespace

TEST(WallGhosts, MatchBruteForceMirrorsIncludingCorners2d) { expectGhostsMatchBruteForce(2, 600, 1); }
TEST(WallGhosts, MatchBruteForceMirrorsIncludingEdgesAndVertices3d) { expectGhostsMatchBruteForce(3, 800, 2); }

// The interpolated velocity halfway between a particle and its single-wall ghost is the wall's.
TEST(WallGhosts, SingleWallGhostAveragesToTheWallVelocity) {
    const std::vector<MirrorWall> walls = unitBoxWalls(2, Vec3d(1, 0, 0));
    WallGhosts g;
    g.configure(walls, {}, GridSpec::covering(Aabb{Vec3d(-1, -1, -1), Vec3d(2, 2, 1)}, 0.1, 2));
    const std::vector<Vec3> x = {Vec3(0.5f, 0.97f, 0)}, v = {Vec3(0.3f, -0.2f, 0)};
    g.rebuild(x.data(), 1, CubicSplineKernel(0.1f, 2));
    ASSERT_EQ(g.size(), 1u);
    EXPECT_NEAR(g.positions()[0].y(), 1.03, 1e-6);
    EXPECT_LT((0.5 * (v[0] + g.velocity(0, v[0])) - Vec3(1, 0, 0)).norm(), 1e-6);
    // 2D: ω along z is tangential to every wall and kept (wall_ghosts.h note).
    EXPECT_EQ(g.microrotation(0, Vec3(0, 0, 2)), Vec3(0, 0, 2));
}

namespace {

struct ProfileFit {
    double l2 = 0, max = 0;  // over the lid speed U
};

// Steady flow in a long closed channel of height H whose lid slides at U, away from the end walls: the
// lid's Couette flow plus the pressure-driven return flow that closes the flux, u = U η(3η − 2) with
// η = y/H (zero net flux, u(0) = 0, u(H) = U). Re = U H/ν = 1, so the flow is Stokes flow; the slowest
// transient decays like exp(−π² ν t/H²), < 1 % of the start after t = 0.5 H²/ν.
ProfileFit shallowChannelProfile(bool ghosts) {
    const double H = 0.1, L = 0.8, U = 0.1, nu = 0.01, r = 0.0025;
    Json effects = {{"viscosity", {{"nu", nu}}}};
    if (ghosts) effects["no_slip_walls"] = Json::object();
    Json scene = {
        {"simulation", {{"dimension", 2}, {"particle_radius", r}, {"end_time", 1.0}, {"fps", 10},
                        // Δt ≤ 0.2 (2r)²/ν. At 0.4 (2r)²/ν the explicit viscosity is marginal here: measured
                        // 0.4–0.8 m/s spurious speeds at the channel's ends with either wall treatment.
                        {"time_step", {{"max", 5e-4}}},
                        // The paper's Jacobi solve, whose pressure is never negative. The CG solve corrects
                        // expansion too, with negative pressures, and in this closed shear flow that pulls
                        // particles together (the tensile instability): measured bursts of 10⁵ Pa and 0.4–1.9
                        // m/s in a 0.1 m/s flow from the lid's corners, and a profile error that swung
                        // between 0.038 and 0.17 U with the build flags and Δt (Jacobi: 0.017–0.019 U).
                        {"pressure", {{"iteration", "jacobi"}}}}},
        {"fluid", {{"density", 1000}, {"blocks", {{{"min", {0, 0}}, {"max", {L, H}}}}}}},
        {"boundaries", {{{"shape", "box"}, {"min", {0, 0}}, {"max", {L, H}}, {"lid_velocity", {U, 0}}}}},
        {"effects", effects}};
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    const double tEnd = 0.6 * H * H / nu;
    while (sim.time() < tEnd) sim.step(tEnd);
    sim.updateNeighborhoods();
    sim.computeDensities();
    const ParticleData data = particleData(sim);
    // Average over x in the middle half (the end walls' recirculation reaches ~H into the channel).
    const int ny = 16;
    ProfileFit fit;
    for (int k = 1; k < ny; ++k) {
        const double y = H * k / ny, eta = y / H;
        std::vector<Vec3d> pts;
        for (double xs = 0.3 * L; xs <= 0.7 * L + 1e-9; xs += 0.05 * L) pts.push_back(Vec3d(xs, y, 0));
        double u = 0;
        for (const Vec3d& w : sampleVelocity(data, sim.kernel(), pts)) u += w.x() / pts.size();
        const double e = std::abs(u - U * eta * (3 * eta - 2)) / U;
        std::printf("    y/H %.3f  u/U %+.4f  exact %+.4f\n", eta, u / U, eta * (3 * eta - 2));
        fit.max = std::max(fit.max, e);
        fit.l2 += e * e / (ny - 1);
    }
    fit.l2 = std::sqrt(fit.l2);
    std::printf("  %s: L2 %.4f U, max %.4f U\n", ghosts ? "ghosts" : "wall samples", fit.l2, fit.max);
    return fit;
}

}  // namespace

// Measured (20 particles across H, Δt = 0.5 ms and 0.25 ms, -O3 and -O2 builds): ghosts L2 0.017–0.019 U,
// max 0.031–0.039 U; the wall samples alone L2 0.029–0.032 U, max 0.078–0.083 U. The bounds are the
// ghosts' largest figures plus a third (the profile is resolved by a kernel support of 4 particles; a broken
// mirror, e.g. ghosts with v_g = v_i or without the wall velocity, leaves u(H) far from U and fails them by a
// wide margin).
TEST(NoSlipWalls, ShallowLidDrivenChannelFollowsCouettePoiseuilleProfile) {
    const ProfileFit ghosts = shallowChannelProfile(true);
    EXPECT_LT(ghosts.l2, 0.026);
    EXPECT_LT(ghosts.max, 0.052);
    // The purpose of the ghosts: a closer no-slip profile than the wall samples' friction alone.
    const ProfileFit samples = shallowChannelProfile(false);
    EXPECT_LT(ghosts.l2, samples.l2);
}
