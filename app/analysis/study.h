// `swirl study accuracy`: what accuracy costs in time. Sweeps one solver knob at a time (density and
// divergence tolerance, particle radius, CFL factor, micropolar on/off, XSPH ε) from the defaults of a
// reference scene, with the others held, and measures each run's wall time per simulated second against
// errors that have a reference:
//   - 2D dam break (Koshizuka & Oka 1996): surge front x/L against their measured front;
//   - 2D hydrostatic column: layer pressure against ρ g d (the method of tests/unit/hydrostatic_test.cpp);
//   - lid-driven cavity at Re = 100 and 1000: centre-line velocity against Ghia et al. (1982);
//   - every run: the achieved mean density error per step and the largest particle compression;
//   - the radius sweep: the difference to its finest resolution.
// Writes one CSV per knob, a Markdown report with the machine, date and load, and a gnuplot script with
// its data; PNG plots (error against wall time per simulated second, one curve per knob) when gnuplot is
// installed. The study does not depend on gnuplot: without it, it says so and leaves the script.
#pragma once

#include <string>

namespace swirl {

struct StudyOptions {
    std::string outDir = "docs/accuracy";
    std::string sourceDir = ".";  // where assets/scenes and assets/reference are
    bool quick = false;           // two points per knob at tiny sizes (seconds, for tests)
    int threads = 0;              // 0: all cores
    bool plot = true;             // run gnuplot when it is installed
    std::string command;          // the command line, recorded in the report
};

// Runs the study; returns the process exit code (0 ok, 2 bad reference files or scenes, 4 unwritable output).
int runAccuracyStudy(const StudyOptions& options);

}  // namespace swirl
