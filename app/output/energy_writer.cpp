#include "app/output/energy_writer.h"

#include "app/output/file_util.h"
#include "fluid/effects/micropolar.h"

#include <fstream>
#include <sstream>

namespace swirl {

namespace {

const char* kHeader =
    "frame,time_s,kinetic_J,potential_J,rotational_J,total_J,enstrophy_kg_per_s2,body_work_J,transfer_scale,"
    "transfer_injected_J,region_kinetic_J,region_mean_curl_per_s,outside_particles,outside_kinetic_J,external_work_J,"
    "viscous_dissipation_J,numerical_dissipation_J\n";

// v as a row prints it (9 significant digits), which is what a resumed run reads back.
double printed(double v) {
    std::ostringstream o;
    o.precision(9);
    o << v;
    return std::stod(o.str());
}

}  // namespace

EnergyWriter::EnergyWriter(std::string outDir, const EnergyOutputSettings& s, Simulation& sim)
    : dir_(std::move(outDir)), s_(s), csv_(kHeader) {
    micropolar_ = sim.findEffect<const Micropolar>();
    sim.requestEnergyAccounting();  // the lid's work and the viscosity's dissipation, reported by their effects
}

void EnergyWriter::afterStep(const Simulation& sim) {
    bodyWork_ += sim.boundaryWork();
    externalWork_ += sim.externalPower() * sim.dt() + sim.exchangedEnergy();
    viscousDissipation_ -= sim.physicalPower() * sim.dt();
    if (micropolar_ && micropolar_->settings().mode == MicropolarMode::Bounded) injected_ += micropolar_->lastBudget().injected;
}

void EnergyWriter::writeFrame(Simulation& sim, int frame, bool write) {
    // Sums over this process's particles, then over the processes (collective when distributed).
    const std::size_t n = sim.ownedCount();
    Vec3* x = sim.fluid().get<Vec3>("x").data();
    Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* w = micropolar_ ? sim.fluid().get<Vec3>("micropolar.omega").data() : nullptr;
    const double m = sim.particleMass(), theta = micropolar_ ? micropolar_->settings().microinertia : 0;
    const Vec3d g = sim.gravity();
    auto& r = sim.reducer();
    enum { kKinetic, kPotential, kRotational, kEnstrophy, kRegionKinetic, kRegionCount, kRegionCurl, kOutside,
           kOutsideKinetic, kSums };
    double sums[kSums] = {};
    sums[kKinetic] = r.sum(n, [&](std::size_t i) { return 0.5 * m * v[i].cast<double>().squaredNorm(); });
    sums[kPotential] = r.sum(n, [&](std::size_t i) { return -m * g.dot(x[i].cast<double>()); });
    if (w) sums[kRotational] = r.sum(n, [&](std::size_t i) { return 0.5 * m * theta * w[i].cast<double>().squaredNorm(); });
    const bool stepped = sim.stepCount() > 0;
    if (stepped) {  // the curl reads neighbours' x and v: the halo's copies as their owners have them now
        sim.refreshHalo(x);
        sim.refreshHalo(v);
    }
    const OperatorContext ops = sim.operators();
    // The neighbor lists are those of the last step's search (positions have moved by Δt v since).
    auto curl = [&](std::size_t i) -> Vec3d { return differenceCurl(ops, i, v, nullptr, false).cast<double>(); };
    if (stepped) sums[kEnstrophy] = r.sum(n, [&](std::size_t i) { return m * curl(i).squaredNorm(); });
    if (s_.region && stepped) {
        const Aabb box = *s_.region;
        auto inside = [&](std::size_t i) { return box.contains(x[i].cast<double>()); };
        sums[kRegionKinetic] = r.sum(n, [&](std::size_t i) { return inside(i) ? 0.5 * m * v[i].cast<double>().squaredNorm() : 0.0; });
        sums[kRegionCount] = r.sum(n, [&](std::size_t i) { return inside(i) ? 1.0 : 0.0; });
        sums[kRegionCurl] = r.sum(n, [&](std::size_t i) { return inside(i) ? curl(i).norm() : 0.0; });
    }
    // Spray that has left an open domain falls freely and would dominate kinetic_J over a long run.
    const Aabb& domain = sim.settings().domain;
    auto outside = [&](std::size_t i) { return !domain.contains(x[i].cast<double>()); };
    sums[kOutside] = r.sum(n, [&](std::size_t i) { return outside(i) ? 1.0 : 0.0; });
    sums[kOutsideKinetic] = r.sum(n, [&](std::size_t i) { return outside(i) ? 0.5 * m * v[i].cast<double>().squaredNorm() : 0.0; });
    sim.sumOverProcesses(sums, kSums);
    if (!write) return;
    const double kinetic = sums[kKinetic], potential = sums[kPotential], rotational = sums[kRotational];
    const double enstrophy = sums[kEnstrophy], regionKinetic = sums[kRegionKinetic];
    const double regionCurl = sums[kRegionCount] > 0 ? sums[kRegionCurl] / sums[kRegionCount] : 0.0;
    const double outsideCount = sums[kOutside], outsideKinetic = sums[kOutsideKinetic];
    const double scale = micropolar_ && micropolar_->settings().mode == MicropolarMode::Bounded ? micropolar_->lastBudget().scale : 1.0;
    const double total = kinetic + potential + rotational;
    // The sums carried from row to row are those the file holds, so that a run resumed from it (resume) goes on
    // with the same bits as one that was not interrupted.
    if (!initialEnergy_) initialEnergy_ = printed(total);
    bodyWork_ = printed(bodyWork_), injected_ = printed(injected_);
    externalWork_ = printed(externalWork_), viscousDissipation_ = printed(viscousDissipation_);
    // What the numerics took since the first row, the transfer's input added back: Σ of the bounded mode's D.
    const double numerical = *initialEnergy_ - total + bodyWork_ + externalWork_ - viscousDissipation_ + injected_;
    std::ostringstream row;
    row.precision(9);
    row << frame << ',' << sim.time() << ',' << kinetic << ',' << potential << ',' << rotational << ',' << total << ','
        << enstrophy << ',' << bodyWork_ << ',' << scale << ',' << injected_ << ',' << regionKinetic << ',' << regionCurl << ','
        << outsideCount << ',' << outsideKinetic << ',' << externalWork_ << ',' << viscousDissipation_ << ',' << numerical
        << '\n';
    csv_ += row.str();
    writeFileAtomically(dir_ + "/energy.csv", csv_);
}

void EnergyWriter::resume(int frames) {
    std::ifstream in(dir_ + "/energy.csv");
    std::string line;
    csv_ = kHeader;
    if (!std::getline(in, line)) return;  // header
    while (std::getline(in, line)) {
        std::istringstream cells(line);
        std::string cell;
        std::vector<double> values;
        while (std::getline(cells, cell, ',')) values.push_back(std::stod(cell));
        if (values.size() < 10 || values[0] > frames) break;
        if (!initialEnergy_) initialEnergy_ = values[5];
        bodyWork_ = values[7];
        injected_ = values[9];
        if (values.size() >= 16) externalWork_ = values[14], viscousDissipation_ = values[15];
        csv_ += line + "\n";
    }
}

}  // namespace swirl
