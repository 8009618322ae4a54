#include "fluid/wall_ghosts.h"

#include "fluid/parallel.h"

#include <stdexcept>

namespace swirl {

namespace {

// Bit sets over the walls that use each axis at most once (a particle near both faces of a thin channel
// is mirrored across each, but not across both at once: that image lies farther than h).
bool distinctAxes(unsigned mask, const std::vector<MirrorWall>& walls) {
    unsigned axes = 0;
    for (std::size_t w = 0; w < walls.size(); ++w)
        if (mask & (1u << w)) {
            const unsigned bit = 1u << walls[w].axis;
            if (axes & bit) return false;
            axes |= bit;
        }
    return true;
}

}  // namespace

void WallGhosts::configure(std::vector<MirrorWall> walls, std::vector<std::uint8_t> replaced, const GridSpec& spec) {
    if (walls.size() > std::size_t(kMaxWalls)) throw std::invalid_argument("WallGhosts: at most 6 walls");
    walls_ = std::move(walls);
    replaced_ = std::move(replaced);
    spec_ = spec;
    for (unsigned mask = 1; mask < (1u << walls_.size()); ++mask) {
        Image& im = images_[mask];
        im.valid = distinctAxes(mask, walls_);
        if (!im.valid) continue;
        int k = 0;
        Vec3d sumVelocity = Vec3d::Zero();
        for (std::size_t w = 0; w < walls_.size(); ++w) {
            if (!(mask & (1u << w))) continue;
            const MirrorWall& wall = walls_[w];
            ++k;
            sumVelocity += wall.velocity;
            im.positionSign[wall.axis] = -1;
            im.positionOffset[wall.axis] = Real(2 * wall.position);
            im.omegaSign[wall.axis] = -1;  // ω_g = (I − 2 n nᵀ) ω: the normal component flips
        }
        // The mean over the orders of k successive mirrors v → 2 v_w − v (header note).
        im.velocitySign = k % 2 ? Real(-1) : Real(1);
        im.velocityOffset = k % 2 ? Vec3((2.0 / k) * sumVelocity.cast<Real>()) : Vec3::Zero();
    }
}

void WallGhosts::rebuild(const Vec3* x, std::size_t n, const CubicSplineKernel& kernel) {
    h_ = kernel.supportRadius();
    if (nearMask_.size() < n) nearMask_.resize(n);
    const std::size_t chunks = chunkCount(n);
    if (chunkOffset_.size() < chunks + 1) chunkOffset_.resize(chunks + 1);
    const std::size_t nw = walls_.size();
    const double h = h_;
    auto ghostsOf = [&](unsigned near) {
        int c = 0;
        for (unsigned s = near; s; s = (s - 1) & near) c += images_[s].valid;
        return c;
    };
    // Pass 1: which walls each particle is near, and the ghosts per chunk.
    forEachChunk(n, [&](std::size_t b, std::size_t e) {
        Index c = 0;
        for (std::size_t i = b; i < e; ++i) {
            unsigned near = 0;
            bool inside = true;
            for (std::size_t w = 0; w < nw; ++w) {
                const MirrorWall& wall = walls_[w];
                const double d = wall.side * (double(x[i][wall.axis]) - wall.position);
                inside &= d > 0;
                if (d < h) near |= 1u << w;
            }
            // A particle past any wall plane gets no ghost: its mirror would lie in the fluid, and one that
            // escaped through a corner would otherwise be dragged along the lid's plane for ever.
            if (!inside) near = 0;
            nearMask_[i] = std::uint8_t(near);
            c += Index(ghostsOf(near));
        }
        chunkOffset_[b / kChunk + 1] = c;
    });
    chunkOffset_[0] = 0;
    for (std::size_t c = 0; c < chunks; ++c) chunkOffset_[c + 1] += chunkOffset_[c];
    count_ = chunks ? chunkOffset_[chunks] : 0;
    if (x_.size() < count_) {
        x_.resize(count_);
        source_.resize(count_);
        image_.resize(count_);
    }
    // Pass 2: positions, in particle order, each particle's images by increasing bit set.
    forEachChunk(n, [&](std::size_t b, std::size_t e) {
        Index g = chunkOffset_[b / kChunk];
        for (std::size_t i = b; i < e; ++i) {
            const unsigned near = nearMask_[i];
            if (!near) continue;
            // Submasks in increasing order: enumerate all and keep those inside `near`.
            for (unsigned s = 1; s <= near; ++s) {
                if ((s & near) != s || !images_[s].valid) continue;
                const Image& im = images_[s];
                x_[g] = Vec3(im.positionSign[0] * x[i][0], im.positionSign[1] * x[i][1], im.positionSign[2] * x[i][2]) +
                        im.positionOffset;
                source_[g] = Index(i);
                image_[g] = std::uint8_t(s);
                ++g;
            }
        }
    });
    grid_.build(spec_, x_.data(), count_);
    findNeighbors(x, n, grid_, h_, false, &kernel, neighbors_);
}

std::size_t WallGhosts::memoryBytes() const {
    return nearMask_.capacity() + chunkOffset_.capacity() * sizeof(Index) + x_.capacity() * sizeof(Vec3) +
           source_.capacity() * sizeof(Index) + image_.capacity() + replaced_.capacity() + grid_.memoryBytes() +
           neighbors_.memoryBytes();
}

}  // namespace swirl
