// Checkpoints of a run (`swirl run --checkpoint-every N`, SIGINT/SIGTERM) and their reading (`swirl resume`).
//
// A checkpoint holds everything the next step and the run loop read, so that a resumed run continues bit
// for bit: every persistent field of the fluid and boundary stores in their current (sorted) order (x, v,
// a, density, DFSPH's κ warm starts, micropolar ω, ...; scratch fields are recomputed within a step), the
// simulation's clock (fluid/simulation.h SimulationState), each effect's own state (Effect::saveState: the
// emitter's distance travelled, the rigid bodies' Bullet state), the run guard's counters, the frame counter,
// the run statistics and stage timers, bodies.csv so far and the preview contact sheet's tiles.
//
// File layout (little-endian, as the machine writes it; checkpoints are not meant to move between
// architectures):
//   "SWIRLCKP"  u32 format  u64 payload bytes  payload  u64 FNV-1a-64 of everything before it
// and the payload starts with the swirl version, the hash of the resolved scene JSON (after --set), the
// thread count and a JSON record of how the run was started (scene path, overrides, end time, summary path).
// Readers check, in this order: magic, format version, size (truncated), checksum (corrupt), swirl version;
// the runner then checks the scene hash. Every failure is a CheckpointError naming the file.
#pragma once

#include "app/output/image.h"
#include "app/run/run_statistics.h"
#include "app/scene/scene_schema.h"
#include "fluid/simulation.h"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace swirl {

struct CheckpointError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

constexpr std::uint32_t kCheckpointFormat = 1;
// The version of this build (CMake's project version).
const char* swirlVersion();

// FNV-1a 64 of the resolved scene's compact JSON text: two runs share checkpoints only when it matches.
std::uint64_t sceneHash(const Json& resolved);

struct CheckpointHeader {
    std::uint32_t format = kCheckpointFormat;
    std::string version = swirlVersion();
    std::uint64_t sceneHash = 0;
    int threads = 0;
};

// The run loop's own state, next to the simulation's.
struct RunProgress {
    Json run = Json::object();  // scene (absolute path), overrides, end_time, summary, checkpoint_every
    int frame = 0;              // frames written so far
    RunStatistics stats;
    std::vector<double> guard;  // StepGuard::saveState
    double wallSeconds = 0;     // wall time of the run before this checkpoint, s
    std::vector<StageTimer::Stage> timers;
    std::string bodiesCsv;       // bodies.csv so far (empty without bodies)
    std::vector<Image> thumbnails;  // preview contact-sheet tiles so far
};

// The whole checkpoint as bytes.
std::string encodeCheckpoint(const CheckpointHeader& header, const RunProgress& progress, const Simulation& sim);

struct CheckpointFile {
    std::string path;
    CheckpointHeader header;
    RunProgress progress;
    long step = 0;
    double time = 0;             // s
    std::string bytes;           // the file
    std::size_t simulationAt = 0;  // where the simulation's part starts in `bytes`
};

// Reads and checks a checkpoint (magic, format, size, checksum, version) and decodes the run record;
// throws CheckpointError naming `path` and what is wrong.
CheckpointFile readCheckpoint(const std::string& path);
CheckpointFile decodeCheckpoint(std::string bytes, const std::string& path);

// What RunProgress::run records so that `swirl resume` continues the run as it was started.
struct RunRecord {
    std::string scenePath;               // made absolute in the record
    std::vector<std::string> overrides;  // --set, in order
    double endTime = 0;                  // s
    std::string summaryPath;             // --summary (made absolute; empty: none)
    long checkpointEvery = 0;            // steps
};
Json encodeRunRecord(const RunRecord& r);
// The record of `file`; `scenePath`, when not empty, replaces the recorded scene (swirl resume --scene). Throws
// CheckpointError when the record is incomplete.
RunRecord decodeRunRecord(const CheckpointFile& file, const std::string& scenePath = "");
// Throws CheckpointError unless `resolved` (the record's scene with its overrides) is the scene `file` was written for.
void checkSceneMatches(const CheckpointFile& file, const Json& resolved, const std::string& scenePath);

// Copies the checkpoint's particle fields, clock and effect states into `sim`, built and initialized from
// the same scene; throws CheckpointError when the stores or effects do not match the scene's.
void restoreSimulation(const CheckpointFile& file, Simulation& sim);

// Writes `bytes` atomically as dir/checkpoint.<step>.swck and removes all but the two newest checkpoints
// there (the previous one survives a crash during the write). Returns the path written.
std::string writeCheckpointFile(const std::string& dir, long step, const std::string& bytes);

// dir/checkpoint.<step>.swck, the step zero-padded to nine digits (name order is step order).
std::string checkpointPath(const std::string& dir, long step);

// `path` itself if it is a file, else the newest checkpoint.*.swck in the directory `path`; throws
// CheckpointError when there is none.
std::string findCheckpoint(const std::string& path);

}  // namespace swirl
