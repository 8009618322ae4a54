// Rigid bodies in a fluid stepped on several MPI ranks (issue 19), run by ctest with mpirun on 2 and 4 ranks. The
// scene (the argument) has one body whose wetted surface lies in the regions of several ranks:
//   - tests/data/mpi/falling_box_3d.json: a dynamic box of twice the water's density thrown sideways into a tank
//     across the ranks' cut, with the bounded micropolar model and its body spin exchange (2/15 s);
//   - tests/data/mpi/propeller_3d.json: the propeller on its motor, straddling the cut, with the bounded
//     micropolar model (1/6 s).
// What runs distributed: each rank sums its own fluid particles' reactions on the body (pressure, viscosity, XSPH,
// micropolar transfer and spin), the totals are summed in rank order, and every rank steps its own copy of the
// Bullet world with the same bits; the body's samples are on every rank (docs/scale-out.md says why).
// Checks:
//   - the body does lie across ranks: fluid owned by at least 2 ranks touches it at every frame (else the test
//     would prove nothing about the sums over ranks);
//   - every rank holds the same body state, bit for bit, at every frame;
//   - per frame (1/30 s), the fluid's force on the body, averaged over the frame, matches one process alone within
//     1 % of its magnitude; its torque and the motor's within 1 % of the largest magnitude in the run alone (the
//     torque on the box passes through zero, where a relative error means nothing). The tolerance;
//     measured 2e-5 to 2e-3 (docs/scale-out.md). Leaving out any of the three sums over ranks (the coupling's
//     force, the implicit pressure solve's body response, the spin exchange's B and S) fails it (measured 7e-3 to
//     1.0). The runs are short because the flows are chaotic: one process alone, with the body placed 0.1 µm off,
//     differs from itself by 4e-2 at 1/6 s on the propeller, and the box's flow jumps to 6e-3 at 0.153 s (a
//     discrete event, there alone too), so a later frame-by-frame comparison measures the flow, not the ranks;
//     the test prints that control;
//   - the particle count stays that of one process.
// Prints the per-frame figures on rank 0; exit code 0 when every check passes on every rank.
#include "app/scene/scene.h"
#include "coupling/rigid_coupling.h"
#include "distributed/communicator.h"
#include "distributed/mpi_distribution.h"
#include "fluid/checksum.h"
#include "mpi_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace swirl;

namespace {

using test::expect;

struct Frame {
    Vec3d force{0, 0, 0}, torque{0, 0, 0}, centre{0, 0, 0};  // N, N m, m: the frame's means, the end's centre
    double motorTorque = 0;                                  // N m, the frame's mean
    std::uint64_t stateBits = 0;                             // hash of the body's state on this rank
    std::uint64_t touching = 0;                              // this rank's owned fluid particles next to the body
};

struct Result {
    std::vector<Frame> frames;
    double count = 0;
    bool countKept = true;
    long steps = 0;
};

constexpr double kShift = 1e-7;  // m

std::uint64_t touchingBody(Simulation& sim, std::int32_t body) {
    const BoundaryReactions& r = *sim.boundaryReactions();
    const auto& bn = sim.boundaryNeighbors();
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < sim.ownedCount(); ++i) {
        const Index* b = bn.begin(i);
        bool touches = false;
        for (Index k = 0, c = bn.count(i); k < c && !touches; ++k) touches = r.bodyOf(b[k]) == body;
        n += touches;
    }
    return n;
}

std::uint64_t stateHash(const BodyState& s) {
    std::uint64_t h = fnv1a(s.centreOfMass.data(), sizeof(Vec3d));
    h = fnv1a(s.orientation.coeffs().data(), 4 * sizeof(double), h);
    h = fnv1a(s.linearVelocity.data(), sizeof(Vec3d), h);
    h = fnv1a(s.angularVelocity.data(), sizeof(Vec3d), h);
    return fnv1a(s.fluidForce.data(), sizeof(Vec3d), h);
}

Result run(const Communicator* comm, const std::string& file, double shift = 0) {
    std::unique_ptr<MpiDistribution> distribution;
    if (comm) distribution = std::make_unique<MpiDistribution>(*comm);
    Json resolved = loadScene(file, {});
    resolved["rigid_bodies"][0]["position"][0] = resolved["rigid_bodies"][0]["position"][0].get<double>() + shift;
    BuiltScene scene = buildScene(resolved, file, distribution.get());
    Simulation& sim = *scene.simulation;
    RigidCoupling& rigid = *scene.rigid;
    Result r;
    const double start = sim.totalFluidCount();
    const int frames = int(std::lround(scene.endTime * scene.fps));
    rigid.restartAverages();
    for (int f = 1; f <= frames; ++f) {
        const double frameTime = f / scene.fps;
        while (sim.time() < frameTime - 1e-12) {
            sim.step(frameTime);
            ++r.steps;
            r.countKept &= sim.totalFluidCount() == start;
        }
        const BodyState& s = rigid.states()[0];
        Frame fr;
        fr.force = s.meanFluidForce;
        fr.torque = s.meanFluidTorque;
        fr.motorTorque = s.meanMotorTorque;
        fr.centre = s.centreOfMass;
        fr.stateBits = stateHash(s);
        fr.touching = touchingBody(sim, 0);
        r.frames.push_back(fr);
        rigid.restartAverages();
    }
    r.count = sim.totalFluidCount();
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    const Communicator& comm = Communicator::world();
    const std::string file = test::sceneArgument(argc, argv, "mpi_bodies_test");
    const auto threads = test::coresPerRank(comm);
    const Result a = run(&comm, file);
    // One process alone on rank 0 (the others wait at the next collective), and alone again with the body placed
    // 0.1 µm off (a few float ulps of its samples' positions): how much the flow itself amplifies round-off.
    Result alone, shifted;
    if (comm.rank() == 0) alone = run(nullptr, file), shifted = run(nullptr, file, kShift);
    const bool rank0 = comm.rank() == 0;

    bool straddles = true, sameEverywhere = true;
    double worstForce = 0, worstTorque = 0, worstMotor = 0, worstCentre = 0, largestTorque = 0, largestMotor = 0;
    for (const Frame& f : alone.frames) {
        largestTorque = std::max(largestTorque, f.torque.norm());
        largestMotor = std::max(largestMotor, std::abs(f.motorTorque));
    }
    if (rank0) std::printf("%s on %d ranks: %ld steps (alone %ld)\n", file.c_str(), comm.size(), a.steps, alone.steps);
    for (std::size_t k = 0; k < a.frames.size(); ++k) {
        const Frame& f = a.frames[k];
        const auto touching = comm.allGather(f.touching);
        const auto bits = comm.allGather(f.stateBits);
        int ranksTouching = 0;
        for (std::size_t q = 0; q < touching.size(); ++q) {
            ranksTouching += touching[q] > 0;
            sameEverywhere &= bits[q] == bits[0];
        }
        straddles &= ranksTouching >= 2;
        if (!rank0 || k >= alone.frames.size()) continue;
        const Frame& o = alone.frames[k];
        const double dF = (f.force - o.force).norm() / std::max(o.force.norm(), 1e-12);
        const double dT = (f.torque - o.torque).norm() / std::max(largestTorque, 1e-12);
        const double dM = largestMotor > 0 ? std::abs(f.motorTorque - o.motorTorque) / largestMotor : 0.0;
        worstForce = std::max(worstForce, dF);
        worstTorque = std::max(worstTorque, dT);
        worstMotor = std::max(worstMotor, dM);
        worstCentre = std::max(worstCentre, (f.centre - o.centre).norm());
        std::printf("frame %2zu: %d ranks touch it (", k + 1, ranksTouching);
        for (std::size_t q = 0; q < touching.size(); ++q) std::printf("%s%llu", q ? " " : "", (unsigned long long)touching[q]);
        std::printf("); F = (%.4f %.4f %.4f) N, alone (%.4f %.4f %.4f): %.2e; torque %.2e; motor %.4f N m (alone %.4f): %.2e\n",
                    f.force.x(), f.force.y(), f.force.z(), o.force.x(), o.force.y(), o.force.z(), dF, dT,
                    f.motorTorque, o.motorTorque, dM);
    }
    double shiftedForce = 0;
    for (std::size_t k = 0; rank0 && k < alone.frames.size() && k < shifted.frames.size(); ++k)
        shiftedForce = std::max(shiftedForce, (shifted.frames[k].force - alone.frames[k].force).norm() /
                                                  std::max(alone.frames[k].force.norm(), 1e-12));
    if (rank0)
        std::printf("worst over frames: force %.2e of |F|, torque %.2e and motor torque %.2e of their largest, "
                    "centre of mass %.2e m; alone with the body %.0e m off: force %.2e of |F|\n",
                    worstForce, worstTorque, worstMotor, worstCentre, kShift, shiftedForce);
    expect(comm, !rank0 || a.frames.size() == alone.frames.size(), "as many frames as one process");
    expect(comm, straddles, "fluid owned by at least 2 ranks touches the body at every frame");
    expect(comm, sameEverywhere, "every rank holds the same body state, bit for bit, at every frame");
    expect(comm, a.countKept && (!rank0 || a.count == alone.count), "the fluid particle count equals one process's");
    expect(comm, worstForce <= 0.01, "the fluid's force on the body per frame within 1 % of one process alone");
    expect(comm, worstTorque <= 0.01 && worstMotor <= 0.01,
           "its torque and the motor's per frame within 1 % of their largest, as one process alone");
    return test::mpiFailures() == 0 ? 0 : 1;
}
