// Domain decomposition under MPI (issue 19), run by ctest with mpirun on 1, 2 and 4 ranks:
//   - halo correctness: with each rank searching only its own particles plus its halo, every particle's
//     neighbour set (by global id) equals the brute-force set over all particles on one rank, and its density
//     sum equals the brute-force one within float round-off (the sums' order differs);
//   - the one-process halo census (the planning figures) counts exactly the halo the exchange delivers;
//   - migration under a violent displacement (every particle moved up to 5 cells, as in the water-drop stress
//     case's splash) loses and duplicates no particle, and afterwards every particle is on its owner.
// Exit code 0 when every check passes on every rank; the failing checks are printed by rank 0.
#include "distributed/communicator.h"
#include "mpi_check.h"
#include "distributed/domain.h"
#include "fluid/kernel.h"
#include "fluid/neighborhood.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

using namespace swirl;

namespace {

using test::expect;

// A deterministic jitter in [-0.5, 0.5) from an integer (the same on every rank, no RNG state).
double jitter(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    k *= 0xc4ceb9fe1a85ec53ULL;
    k ^= k >> 33;
    return double(k >> 11) / double(1ULL << 53) - 0.5;
}

struct Case {
    int dimension;
    double spacing;   // 2r, m
    Vec3d blockMin, blockMax;
    Aabb domain;
};

// The block's lattice, each point moved by up to ±0.3 spacing: ids are lattice order.
std::vector<Vec3> blockPositions(const Case& c) {
    std::vector<Vec3> x;
    const int nz = c.dimension == 3 ? int(std::round((c.blockMax[2] - c.blockMin[2]) / c.spacing)) : 1;
    const int ny = int(std::round((c.blockMax[1] - c.blockMin[1]) / c.spacing));
    const int nx = int(std::round((c.blockMax[0] - c.blockMin[0]) / c.spacing));
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::uint64_t id = x.size();
                Vec3d p(c.blockMin[0] + (i + 0.5) * c.spacing, c.blockMin[1] + (j + 0.5) * c.spacing,
                        c.dimension == 3 ? c.blockMin[2] + (k + 0.5) * c.spacing : 0.0);
                for (int a = 0; a < c.dimension; ++a) p[a] += 0.6 * c.spacing * jitter(3 * id + std::uint64_t(a));
                x.push_back(p.cast<Real>());
            }
    return x;
}

ParticleStore makeStore() {
    ParticleStore s;
    s.add<Vec3>("x");
    s.add<Vec3>("v");
    s.add<std::uint64_t>("id", 0);
    return s;
}

// Every rank's ids, gathered: true if they are exactly 0 … total−1, each once.
bool idsComplete(const Communicator& comm, const ParticleStore& s, std::size_t total) {
    const auto& id = s.get<std::uint64_t>("id");
    std::vector<unsigned char> mine(id.size() * sizeof(std::uint64_t));
    if (!mine.empty()) std::memcpy(mine.data(), id.data(), mine.size());
    const auto all = comm.allGatherBytes(mine);
    std::vector<std::uint64_t> ids(all.size() / sizeof(std::uint64_t));
    if (!ids.empty()) std::memcpy(ids.data(), all.data(), all.size());
    std::sort(ids.begin(), ids.end());
    if (ids.size() != total) return false;
    for (std::size_t k = 0; k < total; ++k)
        if (ids[k] != k) return false;
    return true;
}

bool everyParticleOnItsOwner(const Communicator& comm, const Domain& d, const ParticleStore& s) {
    const Vec3* x = s.get<Vec3>("x").data();
    for (std::size_t i = 0; i < s.size(); ++i)
        if (d.owner(x[i]) != comm.rank()) return false;
    return true;
}

// Per owned particle, as sent to rank 0: id, density sum, neighbour count, then the neighbours' ids.
void appendRecord(std::vector<unsigned char>& out, std::uint64_t id, double density, const std::vector<std::uint64_t>& neighbours) {
    const std::uint64_t count = neighbours.size();
    const std::size_t at = out.size();
    out.resize(at + 3 * sizeof(std::uint64_t) + count * sizeof(std::uint64_t));
    std::memcpy(out.data() + at, &id, 8);
    std::memcpy(out.data() + at + 8, &density, 8);
    std::memcpy(out.data() + at + 16, &count, 8);
    if (count) std::memcpy(out.data() + at + 24, neighbours.data(), count * 8);
}

void haloCase(const Communicator& comm, const Case& c, const char* name) {
    const double h = 2 * c.spacing;  // support radius: 4r
    const CubicSplineKernel kernel(Real(h), c.dimension);
    const GridSpec cells = GridSpec::covering(c.domain, h, c.dimension);
    const std::vector<Vec3> all = blockPositions(c);

    // Everything starts on rank 0; balance, then migrate.
    ParticleStore s = makeStore();
    if (comm.rank() == 0) {
        s.resize(all.size());
        for (std::size_t i = 0; i < all.size(); ++i) {
            s.get<Vec3>("x")[i] = all[i];
            s.get<Vec3>("v")[i] = Vec3(Real(i), 0, 0);
            s.get<std::uint64_t>("id")[i] = i;
        }
    }
    Domain d(comm, cells);
    const double imbalance = d.rebalance(s.get<Vec3>("x").data(), s.size());
    d.migrate(s);
    expect(comm, idsComplete(comm, s, all.size()), std::string(name) + ": migration from one rank keeps every particle once");
    expect(comm, everyParticleOnItsOwner(comm, d, s), std::string(name) + ": every particle is on its owner");
    bool fieldsTravelled = true;
    for (std::size_t i = 0; i < s.size(); ++i)
        fieldsTravelled &= s.get<Vec3>("v")[i][0] == Real(s.get<std::uint64_t>("id")[i]) && s.get<Vec3>("x")[i] == all[s.get<std::uint64_t>("id")[i]];
    expect(comm, fieldsTravelled, std::string(name) + ": each particle's fields travel with it");

    // Search the owned particles among owned + halo.
    d.buildHalo(s);
    std::vector<std::uint64_t> haloIds;
    d.refreshHalo(s.get<std::uint64_t>("id").data(), haloIds);
    const std::size_t owned = s.size();
    const HaloCensus census = haloCensus(d.partition(), cells, all.data(), all.size());
    expect(comm, census.owned[std::size_t(comm.rank())] == owned && census.halo[std::size_t(comm.rank())] == d.haloSize(),
           std::string(name) + ": the one-process halo census counts what the exchange delivers");
    std::vector<Vec3> points(s.get<Vec3>("x").values());
    points.insert(points.end(), d.haloPositions().begin(), d.haloPositions().end());
    std::vector<std::uint64_t> pointIds(s.get<std::uint64_t>("id").values());
    pointIds.insert(pointIds.end(), haloIds.begin(), haloIds.end());
    CellGrid grid;
    grid.build(GridSpec::covering(c.domain, h, c.dimension), points.data(), points.size());
    NeighborList list;
    std::vector<Real> kernelSum(owned, 0);
    findNeighbors(points.data(), owned, grid, Real(h), true, &kernel, list, nullptr, kernelSum.data());
    std::vector<unsigned char> records;
    for (std::size_t i = 0; i < owned; ++i) {
        std::vector<std::uint64_t> ids;
        for (const Index* j = list.begin(i); j != list.end(i); ++j) ids.push_back(pointIds[*j]);
        std::sort(ids.begin(), ids.end());
        appendRecord(records, pointIds[i], double(kernel.W0()) + double(kernelSum[i]), ids);
    }
    const auto gathered = comm.allGatherBytes(records);
    const std::uint64_t haloTotal = comm.sum(d.haloSize());
    const std::uint64_t haloBytes = comm.sum(d.haloStats().positionBytes);

    // Rank 0 checks against brute force over all particles (n² pairs); pairs within 1e-5 h² of the radius
    // may go either way in float and are not compared.
    bool setsEqual = true, densitiesEqual = true, allSeen = true;
    std::size_t pairs = 0, ambiguous = 0;
    double worst = 0;
    if (comm.rank() == 0) {
        std::map<std::uint64_t, std::pair<double, std::vector<std::uint64_t>>> found;
        for (std::size_t b = 0; b < gathered.size();) {
            std::uint64_t id, count;
            double rho;
            std::memcpy(&id, gathered.data() + b, 8);
            std::memcpy(&rho, gathered.data() + b + 8, 8);
            std::memcpy(&count, gathered.data() + b + 16, 8);
            std::vector<std::uint64_t> ids(count);
            if (count) std::memcpy(ids.data(), gathered.data() + b + 24, count * 8);
            found[id] = {rho, ids};
            b += 24 + count * 8;
        }
        allSeen = found.size() == all.size();
        for (std::size_t i = 0; i < all.size() && allSeen; ++i) {
            std::vector<std::uint64_t> near, either;
            double rho = double(kernel.W0());
            for (std::size_t j = 0; j < all.size(); ++j) {
                if (j == i) continue;
                const double d2 = (all[i].cast<double>() - all[j].cast<double>()).squaredNorm();
                if (std::abs(d2 - h * h) < 1e-5 * h * h) {
                    either.push_back(j);
                    continue;
                }
                if (d2 < h * h) {
                    near.push_back(j);
                    rho += double(kernel.W(Real(std::sqrt(d2))));
                }
            }
            ambiguous += either.size();
            std::vector<std::uint64_t> got = found[i].second;
            got.erase(std::remove_if(got.begin(), got.end(),
                                     [&](std::uint64_t j) { return std::find(either.begin(), either.end(), j) != either.end(); }),
                      got.end());
            pairs += near.size();
            if (got != near) setsEqual = false;
            if (either.empty()) {
                const double err = std::abs(found[i].first - rho) / rho;
                worst = std::max(worst, err);
                if (err > 1e-5) densitiesEqual = false;
            }
        }
        std::printf("%s on %d ranks: %zu particles, %zu pairs (%zu at the radius not compared), halo %llu particles "
                    "(%.1f %% of the owned), %llu B of positions; imbalance %.3f; worst density difference %.2e\n",
                    name, comm.size(), all.size(), pairs, ambiguous, (unsigned long long)haloTotal,
                    100.0 * double(haloTotal) / double(all.size()), (unsigned long long)haloBytes, imbalance, worst);
    }
    expect(comm, allSeen, std::string(name) + ": every particle's neighbours reported once");
    expect(comm, setsEqual, std::string(name) + ": neighbour sets with the halo equal the one-rank brute-force sets");
    expect(comm, densitiesEqual, std::string(name) + ": densities with the halo equal brute force within 1e-5");

    // A violent step: every particle moves up to 5 cells in each direction, then migrates to its new owner
    // (same cuts), then the cuts move (rebalance) and particles migrate again.
    Vec3* x = s.get<Vec3>("x").data();
    for (std::size_t i = 0; i < s.size(); ++i) {
        const std::uint64_t id = s.get<std::uint64_t>("id")[i];
        for (int a = 0; a < c.dimension; ++a) x[i][a] += Real(10 * h * jitter(7 * id + 100 + std::uint64_t(a)));
    }
    d.migrate(s);
    expect(comm, idsComplete(comm, s, all.size()) && everyParticleOnItsOwner(comm, d, s),
           std::string(name) + ": migration after a violent displacement loses and duplicates no particle");
    d.rebalance(s.get<Vec3>("x").data(), s.size());
    d.migrate(s);
    expect(comm, idsComplete(comm, s, all.size()) && everyParticleOnItsOwner(comm, d, s),
           std::string(name) + ": migration after rebalancing loses and duplicates no particle");
}

}  // namespace

int main() {
    const Communicator& comm = Communicator::world();
    // A 3D block of 4,000 particles (r = 1 cm) and a 2D block of 2,400, both jittered, in a larger domain
    // (particles thrown beyond it are clamped into its border cells, as the search does).
    haloCase(comm, Case{3, 0.02, {0.1, 0.05, 0.1}, {0.5, 0.45, 0.3}, Aabb{Vec3d(0, 0, 0), Vec3d(1, 0.8, 0.4)}}, "3D block");
    haloCase(comm, Case{2, 0.01, {0.05, 0.05, 0}, {0.65, 0.45, 0}, Aabb{Vec3d(0, 0, 0), Vec3d(1, 0.6, 0)}}, "2D block");
    return test::mpiFailures() == 0 ? 0 : 1;
}
