#include "app/sampling.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace swirl {

std::vector<Vec3d> sampleVelocity(const Simulation& sim, const std::vector<Vec3d>& points) {
    const auto& x = sim.fluid().get<Vec3>("x");
    const auto& v = sim.fluid().get<Vec3>("v");
    const auto& rho = sim.fluid().get<Real>("density");
    const auto& kernel = sim.kernel();
    const double m = sim.particleMass();
    std::vector<Vec3d> out(points.size(), Vec3d::Zero());
    forEachParticle(points.size(), [&](std::size_t q) {
        const Vec3 p = points[q].cast<Real>();
        Vec3d num = Vec3d::Zero();
        double den = 0;
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
            const double w = kernel.W(p - x[i]);
            if (w <= 0) continue;
            const double vw = m / rho[i] * w;
            num += vw * v[i].cast<double>();
            den += vw;
        }
        if (den > 0) out[q] = num / den;
    });
    return out;
}

ReferenceProfile readGhiaProfile(const std::string& csvPath, int re) {
    std::ifstream in(csvPath);
    if (!in) throw std::runtime_error("cannot open reference data " + csvPath);
    std::string line;
    int column = -1;
    ReferenceProfile p;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> cells;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
        if (column < 0) {
            const std::string want = "_Re" + std::to_string(re);
            for (std::size_t c = 0; c < cells.size(); ++c)
                if (cells[c].size() >= want.size() && cells[c].compare(cells[c].size() - want.size(), want.size(), want) == 0)
                    column = int(c);
            if (column < 0) throw std::runtime_error(csvPath + ": no column for Re = " + std::to_string(re));
            continue;
        }
        p.position.push_back(std::stod(cells.at(1)));
        p.value.push_back(std::stod(cells.at(std::size_t(column))));
    }
    return p;
}

ProfileError compareCentreline(const Simulation& sim, const ReferenceProfile& ref, bool vertical, double centre,
                               double lidSpeed) {
    std::vector<Vec3d> points;
    for (double s : ref.position) points.push_back(vertical ? Vec3d(centre, s, 0) : Vec3d(s, centre, 0));
    const std::vector<Vec3d> v = sampleVelocity(sim, points);
    ProfileError e;
    std::size_t n = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
        const double value = (vertical ? v[k][0] : v[k][1]) / lidSpeed;
        e.sampled.push_back(value);
        // The end points lie on the walls, where the reference is the wall velocity itself.
        if (k == 0 || k + 1 == points.size()) continue;
        const double d = value - ref.value[k];
        e.l2 += d * d;
        e.max = std::max(e.max, std::abs(d));
        ++n;
    }
    e.l2 = n ? std::sqrt(e.l2 / double(n)) : 0.0;
    return e;
}

}  // namespace swirl
