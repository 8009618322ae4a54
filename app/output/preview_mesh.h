// A world-space triangle soup with one colour: what the preview draws besides the fluid surface (rigid bodies,
// walls). Kept free of OpenVDB and Bullet so the coupling layer can fill it.
#pragma once

#include "fluid/types.h"

#include <array>
#include <vector>

namespace swirl {

struct PreviewMesh {
    std::vector<std::array<Vec3d, 3>> triangles;  // world space, m; either winding (shading is two-sided)
    Vec3d colour{0.8, 0.8, 0.8};                  // linear RGB in [0, 1]
};

}  // namespace swirl
