// Rigid-body outputs per frame: bodies.csv (one row per body and frame: pose, velocities, the fluid's
// force and torque averaged over the frame, motor torque), bodies.0001.json (transforms for placing the
// meshes in a renderer) and optionally each body's world-space mesh, <name>.0001.obj. Every file is
// written atomically; bodies.csv is rewritten whole each frame, so it is complete after any crash.
#pragma once

#include "coupling/rigid_coupling.h"

#include <string>

namespace swirl {

class BodyWriter {
public:
    BodyWriter(std::string outDir, bool meshes) : dir_(std::move(outDir)), meshes_(meshes) {}
    // Writes frame `frame` (1-based) at time t (s) and restarts the coupling's frame averages.
    void writeFrame(RigidCoupling& rigid, int frame, double time);
    // bodies.csv as written so far (header and rows), for checkpoints: a resumed run appends to it.
    std::string& csv() { return csv_; }

private:
    std::string dir_;
    bool meshes_;
    std::string csv_;
};

}  // namespace swirl
