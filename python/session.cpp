#include "python/session.h"

#include "app/output/file_util.h"
#include "app/output/ply_writer.h"
#include "app/run/checkpoint.h"
#include "app/run/run_limits.h"
#include "app/run/run_loop.h"

#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>

namespace swirl::py {

namespace {

std::string absolutePath(const std::string& p) {
    return p.empty() ? p : std::filesystem::absolute(p).lexically_normal().string();
}

// The same tolerance as the run loop's (app/run/run_loop.cpp): times within 1 ns count as reached.
constexpr double kTimeSlack = 1e-9;  // s

}  // namespace

Session::Session(Json resolved, const std::string& file, std::string scenePath, std::vector<std::string> overrides)
    : resolved_(std::move(resolved)),
      scenePath_(std::move(scenePath)),
      overrides_(std::move(overrides)),
      scene_(buildScene(resolved_, file)),
      guard_(runGuardSettings(scene_)) {
    if (scene_.probes.any()) probes_ = std::make_unique<ProbeWriter>("", scene_.probes, sim());
}

std::unique_ptr<Session> Session::fromFile(const std::string& path, const std::vector<std::string>& overrides) {
    Json resolved = loadScene(path, overrides);
    return std::unique_ptr<Session>(new Session(std::move(resolved), path, absolutePath(path), overrides));
}

std::unique_ptr<Session> Session::fromJson(Json raw, const std::vector<std::string>& overrides, const std::string& file) {
    // The checks and their messages of loadScene (app/scene/scene.cpp), on a document instead of a file.
    if (!raw.is_object()) throw SceneError(file + ": (top level): expected an object");
    for (const auto& o : overrides) applyOverride(raw, o, file);
    Json resolved = resolveScene(raw, file);
    return std::unique_ptr<Session>(new Session(std::move(resolved), file, "", overrides));
}

std::unique_ptr<Session> Session::resume(const std::string& checkpoint, const std::string& scenePath,
                                         const Json* sceneJson) {
    // The steps and messages of resumeRun (app/run/runner.cpp).
    CheckpointFile file = readCheckpoint(findCheckpoint(checkpoint));
    const Json& rec = file.progress.run;
    if (!rec.contains("scene") || !rec.contains("overrides") || !rec.contains("end_time"))
        throw CheckpointError(file.path + ": the checkpoint's run record is incomplete");
    const auto overrides = rec["overrides"].get<std::vector<std::string>>();
    const std::string path = scenePath.empty() ? rec["scene"].get<std::string>() : scenePath;
    std::unique_ptr<Session> s = sceneJson ? fromJson(*sceneJson, overrides, "<dict>") : fromFile(path, overrides);
    if (sceneHash(s->resolved_) != file.header.sceneHash)
        throw CheckpointError(file.path + ": written for another scene: " + (sceneJson ? "<dict>" : path) +
                              " (with the recorded --set overrides) does not resolve to the scene the checkpoint was "
                              "written with (it or a file it names changed, or it is another scene)");
    restoreSimulation(file, s->sim());
    try {
        s->guard_.restoreState(file.progress.guard);
    } catch (const std::invalid_argument& e) {
        throw CheckpointError(file.path + ": " + e.what());
    }
    s->stats_ = file.progress.stats;
    s->sim().timer().restore(file.progress.timers);
    s->frames_ = file.progress.frame;
    return s;
}

double Session::step(double untilTime) {
    Simulation& sim = this->sim();
    // A target behind the clock would give a full step past it (Simulation::computeTimeStep).
    if (!(untilTime > sim.time() + kTimeSlack))
        throw std::invalid_argument("step(until = " + std::to_string(untilTime) + " s): not after the simulation time " +
                                    std::to_string(sim.time()) + " s");
    while (sim.time() >= frames_ / scene_.fps - kTimeSlack) ++frames_;  // frames due now count as written
    const double frameTime = frames_ / scene_.fps, stepStart = sim.time();
    sim.step(std::min(untilTime, frameTime));
    stats_.add(sim.lastStep());
    if (probes_) probes_->afterStep(sim, stepStart);
    // The checks of RunLoop::step, with its messages.
    const GuardViolation violation = guard_.check(sim);
    if (violation) throw RunError(describeViolation(violation, sim));
    const std::string nonFinite = nonFiniteStepError(sim);
    if (!nonFinite.empty()) throw RunError(nonFinite);
    if (sim.time() >= frameTime - kTimeSlack) ++frames_;
    return sim.dt();
}

long Session::runTo(double t) {
    // RunLoop::advance without the writing: the next target is the next frame time or the end.
    long steps = 0;
    while (sim().time() < t - kTimeSlack) {
        const double target = std::min(frames_ / scene_.fps, t);
        if (sim().time() < target - kTimeSlack) {
            step(target);
            ++steps;
        } else {
            ++frames_;  // on a frame time already (a resumed or hand-stepped run): the CLI writes it and moves on
        }
    }
    return steps;
}

int Session::frameNumber() const { return 1 + int(std::floor(sim().time() * scene_.fps + kTimeSlack)); }

std::string Session::writeFrame(const std::string& dir, int frame) const {
    ensureWritableDirectory(dir);  // as `swirl run` makes its --out
    return writeParticleFrame(sim(), dir, frame >= 1 ? frame : frameNumber());
}

void Session::writeProbes(const std::string& dir, bool plot) const {
    if (!probes_) throw std::invalid_argument("write_probes: the scene has no outputs.probes");
    ensureWritableDirectory(dir);
    if (plot) probes_->finish(dir, true);
    else probes_->write(dir);
}

std::string Session::writeCheckpoint(const std::string& dir, double endTime) const {
    // What RunLoop::writeCheckpoint records, less the CLI's per-run files (bodies.csv so far, preview tiles):
    // a `swirl resume` of it starts those anew.
    RunProgress p;
    p.run = {{"scene", scenePath_},
             {"overrides", overrides_},
             {"end_time", endTime >= 0 ? endTime : scene_.endTime},
             {"summary", ""},
             {"checkpoint_every", 0}};
    p.frame = frames_;
    p.stats = stats_;
    p.guard = guard_.saveState();
    p.timers = sim().timer().stages();
    CheckpointHeader h;
    h.sceneHash = sceneHash(resolved_);
    h.threads = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    return writeCheckpointFile(dir, sim().stepCount(), encodeCheckpoint(h, p, sim()));
}

}  // namespace swirl::py
