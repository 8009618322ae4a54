// A scene being run from Python: the built scene and the run loop's bookkeeping that `swirl run` keeps
// (app/run/run_loop.cpp), so that stepping from Python lands on the same times, checks the same guards and
// writes checkpoints that `swirl resume` reads. No pybind11 here: swirl_module.cpp binds it.
#pragma once

#include "app/output/probes.h"
#include "app/run/run_statistics.h"
#include "app/scene/scene.h"
#include "fluid/step_guard.h"

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace swirl::py {

// A run-time guard or a NaN stopped the run; what() is the message `swirl run` prints after "error: ".
struct RunError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

class Session {
public:
    // A scene file with "--set path=value" overrides, as `swirl run` loads it.
    static std::unique_ptr<Session> fromFile(const std::string& path, const std::vector<std::string>& overrides);
    // A scene document (the JSON of a dict); `file` names it in messages.
    static std::unique_ptr<Session> fromJson(Json raw, const std::vector<std::string>& overrides,
                                             const std::string& file);
    // A checkpoint (a file or a run directory's newest) continued from where it was written, as `swirl resume`
    // does. `sceneJson`, when not null, replaces the recorded scene file (a scene built from a dict).
    static std::unique_ptr<Session> resume(const std::string& checkpoint, const std::string& scenePath,
                                           const Json* sceneJson);

    // One step, never past `untilTime` (s) nor the next frame time k/fps, like `swirl run`; throws RunError
    // when a guard stops the run. Returns the step's Δt, s.
    double step(double untilTime);
    // Steps until `t` (s), landing on every frame time on the way like `swirl run --end-time t`, so that the
    // state is bit-identical to the CLI's with the same threads. Returns the number of steps taken.
    long runTo(double t);

    // The frame `swirl run` would write now: 1 at t = 0, k + 1 at t = k/fps.
    int frameNumber() const;
    // Writes particles.NNNN.ply into `dir` (frame < 1: frameNumber()); returns the path.
    std::string writeFrame(const std::string& dir, int frame) const;
    // Writes dir/checkpoint.<step>.swck (keeping the two newest there) that `swirl resume` and resume() read;
    // `endTime` < 0 records the scene's end time as the run's. Returns the path.
    std::string writeCheckpoint(const std::string& dir, double endTime) const;
    // The scene's outputs.probes, sampled after every step (null without probes). writeProbes writes their CSVs
    // (and, with `plot`, the gnuplot script and PNGs) into `dir` as `swirl run` does at its end.
    const ProbeWriter* probes() const { return probes_.get(); }
    void writeProbes(const std::string& dir, bool plot) const;

    Simulation& sim() { return *scene_.simulation; }
    const Simulation& sim() const { return *scene_.simulation; }
    const BuiltScene& scene() const { return scene_; }
    const Json& resolved() const { return resolved_; }
    const RunStatistics& statistics() const { return stats_; }
    const std::string& scenePath() const { return scenePath_; }  // empty for a scene from a dict

private:
    Session(Json resolved, const std::string& file, std::string scenePath, std::vector<std::string> overrides);

    Json resolved_;
    std::string scenePath_;  // absolute, recorded in checkpoints
    std::vector<std::string> overrides_;
    BuiltScene scene_;
    StepGuard guard_;
    RunStatistics stats_;
    int frames_ = 1;  // frames `swirl run` would have written so far (the one at t = 0 included)
    std::unique_ptr<ProbeWriter> probes_;
};

}  // namespace swirl::py
