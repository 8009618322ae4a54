#include "app/analysis/cavity_field.h"

#include <algorithm>
#include <cmath>

namespace swirl {

CavityField sampleCavityField(const ParticleData& p, const CubicSplineKernel& kernel, const Vec3d& origin,
                              double size, double lidSpeed, int n) {
    CavityField f;
    f.n = n;
    std::vector<Vec3d> points;
    points.reserve(std::size_t(n) * n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) points.push_back(origin + size * Vec3d((i + 0.5) / n, (j + 0.5) / n, 0));
    f.velocity = sampleVelocity(p, kernel, points);
    for (Vec3d& v : f.velocity) v /= lidSpeed;
    // ψ from both walls: cell centres sit h/2 from the wall, so the first step is half a cell.
    const double h = 1.0 / n;
    std::vector<double> fromBottom(std::size_t(n) * n), fromLeft(std::size_t(n) * n);
    for (int i = 0; i < n; ++i) {
        double psi = 0;
        for (int j = 0; j < n; ++j) {
            const double u = f.velocity[std::size_t(j) * n + i].x();
            psi += (j == 0 ? 0.5 : 1.0) * h * (j == 0 ? u : 0.5 * (u + f.velocity[std::size_t(j - 1) * n + i].x()));
            fromBottom[std::size_t(j) * n + i] = psi;
        }
    }
    for (int j = 0; j < n; ++j) {
        double psi = 0;
        for (int i = 0; i < n; ++i) {
            const double v = f.velocity[std::size_t(j) * n + i].y();
            psi -= (i == 0 ? 0.5 : 1.0) * h * (i == 0 ? v : 0.5 * (v + f.velocity[std::size_t(j) * n + i - 1].y()));
            fromLeft[std::size_t(j) * n + i] = psi;
        }
    }
    f.streamFunction.resize(std::size_t(n) * n);
    for (std::size_t k = 0; k < f.streamFunction.size(); ++k) f.streamFunction[k] = 0.5 * (fromBottom[k] + fromLeft[k]);
    return f;
}

std::vector<VortexCentre> findVortexCentres(const CavityField& f, double minSeparation, double threshold) {
    const int n = f.n, reach = 2;
    double strongest = 0;
    for (double s : f.streamFunction) strongest = std::max(strongest, std::abs(s));
    std::vector<VortexCentre> out;
    for (int j = reach; j < n - reach; ++j)
        for (int i = reach; i < n - reach; ++i) {
            const double c = f.at(f.streamFunction, i, j);
            if (std::abs(c) < threshold * strongest) continue;
            bool isMin = true, isMax = true;
            for (int dj = -reach; dj <= reach; ++dj)
                for (int di = -reach; di <= reach; ++di) {
                    if (!di && !dj) continue;
                    const double o = f.at(f.streamFunction, i + di, j + dj);
                    isMin &= c < o;
                    isMax &= c > o;
                }
            if (!isMin && !isMax) continue;
            // Parabola through the three values along each axis.
            auto offset = [](double a, double b, double c2) {
                const double d = a - 2 * b + c2;
                return d != 0 ? std::clamp(0.5 * (a - c2) / d, -0.5, 0.5) : 0.0;
            };
            const double ox = offset(f.at(f.streamFunction, i - 1, j), c, f.at(f.streamFunction, i + 1, j));
            const double oy = offset(f.at(f.streamFunction, i, j - 1), c, f.at(f.streamFunction, i, j + 1));
            VortexCentre v;
            v.x = (i + 0.5 + ox) / n;
            v.y = (j + 0.5 + oy) / n;
            v.psi = c;
            v.sense = isMin ? -1 : 1;
            out.push_back(v);
        }
    std::sort(out.begin(), out.end(), [](const VortexCentre& a, const VortexCentre& b) { return std::abs(a.psi) > std::abs(b.psi); });
    // Sampling noise at the particle scale leaves shallow secondary extrema inside one vortex core: keep
    // the strongest of those within `minSeparation` of each other.
    std::vector<VortexCentre> kept;
    for (const VortexCentre& v : out) {
        bool near = false;
        for (const VortexCentre& k : kept) near |= std::hypot(v.x - k.x, v.y - k.y) < minSeparation;
        if (!near) kept.push_back(v);
    }
    out = std::move(kept);
    for (std::size_t k = 0; k < out.size(); ++k) {
        VortexCentre& v = out[k];
        if (k == 0) v.where = "primary";
        else if (v.x < 0.3 && v.y < 0.3) v.where = "bottom-left";
        else if (v.x > 0.7 && v.y < 0.3) v.where = "bottom-right";
        else if (v.x < 0.3 && v.y > 0.7) v.where = "top-left";
        else if (v.x > 0.7 && v.y > 0.7) v.where = "top-right";
        else v.where = "interior";
    }
    return out;
}

namespace {

// A perceptually ordered blue → teal → yellow ramp (speed 0 … ≥ 1).
void ramp(double t, std::uint8_t* rgb) {
    t = std::clamp(t, 0.0, 1.0);
    const double stops[5][3] = {{0.23, 0.30, 0.75}, {0.20, 0.55, 0.80}, {0.25, 0.75, 0.60}, {0.70, 0.85, 0.30}, {0.99, 0.91, 0.15}};
    const double s = t * 4;
    const int k = std::min(3, int(s));
    const double a = s - k;
    for (int c = 0; c < 3; ++c) rgb[c] = std::uint8_t(255 * ((1 - a) * stops[k][c] + a * stops[k + 1][c]));
}

double bilinear(const CavityField& f, const std::vector<double>& g, double x, double y) {
    const int n = f.n;
    const double gx = std::clamp(x * n - 0.5, 0.0, n - 1.0), gy = std::clamp(y * n - 0.5, 0.0, n - 1.0);
    const int i = std::min(int(gx), n - 2), j = std::min(int(gy), n - 2);
    const double a = gx - i, b = gy - j;
    return (1 - a) * (1 - b) * f.at(g, i, j) + a * (1 - b) * f.at(g, i + 1, j) + (1 - a) * b * f.at(g, i, j + 1) +
           a * b * f.at(g, i + 1, j + 1);
}

}  // namespace

Image renderCavityField(const CavityField& f, int pixels) {
    std::vector<double> speed(f.velocity.size());
    for (std::size_t k = 0; k < speed.size(); ++k) speed[k] = f.velocity[k].head<2>().norm();
    double lo = 0, hi = 0;
    for (double s : f.streamFunction) lo = std::min(lo, s), hi = std::max(hi, s);
    // Level index of ψ: uniform steps on the primary side, logarithmic on the corner-vortex side (their
    // |ψ| is 1e-3 … 1e-5 of the primary's).
    auto level = [&](double psi) {
        if (psi <= 0) return lo < 0 ? int(std::floor(20 * psi / -lo)) : 0;
        const double ratio = psi / std::max(hi, 1e-30);
        return 1 + int(std::floor(4 * std::log10(std::max(ratio, 1e-6))));
    };
    Image img;
    img.width = img.height = pixels;
    img.rgb.assign(std::size_t(pixels) * pixels * 3, 0);
    std::vector<int> lv(std::size_t(pixels) * pixels);
    for (int py = 0; py < pixels; ++py)
        for (int px = 0; px < pixels; ++px) {
            const double x = (px + 0.5) / pixels, y = 1 - (py + 0.5) / pixels;
            lv[std::size_t(py) * pixels + px] = level(bilinear(f, f.streamFunction, x, y));
            ramp(bilinear(f, speed, x, y), img.pixel(px, py));
        }
    // Streamlines: pixels where the level changes to the right or below.
    for (int py = 0; py + 1 < pixels; ++py)
        for (int px = 0; px + 1 < pixels; ++px) {
            const int l = lv[std::size_t(py) * pixels + px];
            if (l != lv[std::size_t(py) * pixels + px + 1] || l != lv[std::size_t(py + 1) * pixels + px]) {
                std::uint8_t* c = img.pixel(px, py);
                c[0] = c[1] = c[2] = 20;
            }
        }
    return img;
}

}  // namespace swirl
