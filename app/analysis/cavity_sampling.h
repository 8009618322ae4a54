// `swirl sample`: centre-line profiles, the whole velocity field, stream function and vortex centres of a
// lid-driven cavity frame, and their errors against Ghia et al. (1982) when a Reynolds number is given.
#pragma once

#include <string>
#include <vector>

namespace swirl {

struct CavitySampleOptions {
    std::string scene, frame, outDir = ".", referenceDir = "assets/reference";
    int reynolds = 0;
    int grid = 128;
    double vortexThreshold = 2e-3;
    std::vector<std::string> overrides;  // the --set values the frame was run with (particle radius, ...)
    double lidSpeed = 1.0;
    // Limits on the errors against Ghia (fractions of the lid speed; negative: no limit). Any limit needs
    // reynolds > 0; an error above its limit makes sampleCavity return kExitValidationFailed.
    double maxUL2 = -1, maxUMax = -1, maxVL2 = -1, maxVMax = -1;
    bool anyLimit() const { return maxUL2 >= 0 || maxUMax >= 0 || maxVL2 >= 0 || maxVMax >= 0; }
};

// Writes centreline_u.csv, centreline_v.csv, field.csv, velocity.png, vortices.json (and ghia_errors.json)
// into outDir; returns the process exit code (app/exit_codes.h): kExitValidationFailed when an error exceeds
// its limit (each one named on stderr; the files are written all the same).
int sampleCavity(const CavitySampleOptions& options);

}  // namespace swirl
