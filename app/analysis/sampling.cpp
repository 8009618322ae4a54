#include "app/analysis/sampling.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace swirl {

std::vector<Vec3d> sampleVelocity(const ParticleData& p, const CubicSplineKernel& kernel,
                                  const std::vector<Vec3d>& points) {
    std::vector<Vec3d> out(points.size(), Vec3d::Zero());
    forEachParticle(points.size(), [&](std::size_t q) {
        const Vec3 at = points[q].cast<Real>();
        Vec3d num = Vec3d::Zero();
        double den = 0;
        for (std::size_t i = 0; i < p.x.size(); ++i) {
            const double w = kernel.W(at - p.x[i]);
            if (w <= 0) continue;
            const double vw = w / p.density[i];
            num += vw * p.v[i].cast<double>();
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

std::vector<double> sampleCentreline(const ParticleData& p, const CubicSplineKernel& kernel,
                                     const ReferenceProfile& ref, bool vertical, const Vec3d& origin, double size,
                                     double lidSpeed) {
    std::vector<Vec3d> points;
    for (double s : ref.position)
        points.push_back(origin + size * (vertical ? Vec3d(0.5, s, 0) : Vec3d(s, 0.5, 0)));
    std::vector<double> values;
    for (const Vec3d& v : sampleVelocity(p, kernel, points)) values.push_back((vertical ? v[0] : v[1]) / lidSpeed);
    return values;
}

ProfileError profileError(std::vector<double> sampled, const ReferenceProfile& ref) {
    ProfileError e;
    std::size_t n = 0;
    for (std::size_t k = 0; k < sampled.size() && k < ref.value.size(); ++k) {
        // The end points lie on the walls, where the reference is the wall velocity itself.
        if (k == 0 || k + 1 == sampled.size()) continue;
        const double d = sampled[k] - ref.value[k];
        e.l2 += d * d;
        e.max = std::max(e.max, std::abs(d));
        ++n;
    }
    e.l2 = n ? std::sqrt(e.l2 / double(n)) : 0.0;
    e.sampled = std::move(sampled);
    return e;
}

ProfileError compareCentreline(const ParticleData& p, const CubicSplineKernel& kernel, const ReferenceProfile& ref,
                               bool vertical, const Vec3d& origin, double size, double lidSpeed) {
    return profileError(sampleCentreline(p, kernel, ref, vertical, origin, size, lidSpeed), ref);
}
}  // namespace swirl
