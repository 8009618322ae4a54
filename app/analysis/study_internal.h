// The accuracy study's parts (app/analysis/study.h says what it measures): the reference scenes and knobs
// (study.cpp), one measured run (study_run.cpp), and the CSV, Markdown and plots written from the rows
// (study_report.cpp). Private to those three files.
#pragma once

#include "app/analysis/sampling.h"
#include "app/analysis/study.h"
#include "app/scene/scene.h"

#include <limits>
#include <map>
#include <string>
#include <vector>

namespace swirl::accuracy_study {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The reference scenes. Each knob runs on the ones where its effect shows (see the knob list below).
enum class Bench { DamBreak, Column, Cavity100, Cavity1000 };

struct BenchSpec {
    Bench which;
    const char* id;     // CSV value and file name part
    const char* title;  // for the report
    const char* scene;  // relative to the source directory
    double radius;      // r, m: the study's base resolution
    double endTime;     // s, simulated
    std::vector<std::string> overrides;  // on top of the scene file (besides the radius)
    const char* what;   // what the run is, honestly
};

// One value of a knob on one bench: a label and the overrides that set it.
struct KnobPoint {
    std::string label;
    std::vector<std::string> overrides;
    double radius = 0;  // > 0: replaces the bench's base radius
};

struct KnobOnBench {
    Bench bench;
    std::vector<KnobPoint> points;
};

struct Knob {
    std::string id, title, key, why;
    std::vector<KnobOnBench> runs;
};

// The Koshizuka & Oka (1996) surge front (assets/reference).
struct SurgeReference {
    std::vector<double> T, Z;  // T = t sqrt(2g/L), Z = x_front / L (experiment rows only)
};

// What the run measures against: the references, and how long one run may take.
struct StudyContext {
    std::string sourceDir;
    SurgeReference surge;
    ReferenceProfile ghiaU100, ghiaV100, ghiaU1000, ghiaV1000;
    double wallCapSeconds = 600;  // a run that takes longer is stopped and reported
};

// One run's cost (wall and CPU time, steps, iterations) and errors, by measure name (measureColumns()).
struct RunResult {
    bool ok = true;
    std::string failure;
    std::size_t particles = 0;
    double radius = 0;
    double simSeconds = 0, wallSeconds = 0;
    double cpuSeconds = 0;  // CPU time of all threads in the step: less sensitive than wall time to other jobs
    long steps = 0;
    double pressureIterations = 0, divergenceIterations = 0;  // per step
    long cappedSteps = 0;
    std::map<std::string, double> measures;
    std::vector<double> profile;  // dam break: Z at the reference times; cavity: u on the vertical centre line
};

// One row of the study: a knob's value on a bench and what its run gave.
struct Row {
    const Knob* knob;
    const BenchSpec* bench;
    KnobPoint point;
    RunResult result;
    bool reused = false;  // the same resolved scene ran before (same knob value as the scene default)
};

// Runs a resolved scene of `bench` to its end time under the run-time guards (fluid/step_guard.h) and a wall
// time cap, and measures it. A guard or the cap ends the run as failed (RunResult::failure says why).
RunResult runOne(const StudyContext& ctx, const BenchSpec& bench, const Json& scene, const std::string& path);

// Every measure a run may report, in report order.
const std::vector<std::string>& measureColumns();

// Everything one study wrote about: its knobs, benches and rows, the machine and how long it took.
struct StudyRecord {
    const StudyOptions* options;
    const std::vector<BenchSpec>* benches;
    const std::vector<Knob>* knobs;
    const std::vector<Row>* rows;
    int threads;
    std::string dateStart, loadStart, loadEnd;
    double seconds;
    const BenchSpec& bench(Bench b) const;
};

// Machine facts for the report: the load average now, the time now.
std::string loadAverage();
std::string utcNow();

// Writes one CSV per knob, the plot data and gnuplot script (and the PNGs when gnuplot runs), and README.md.
// Throws on a write failure.
void writeStudy(const StudyRecord& record);

}  // namespace swirl::accuracy_study
