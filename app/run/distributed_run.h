// `swirl run` started as several MPI ranks (mpirun -np N, N > 1): the scene stepped on N ranks through the
// distributed layer (distributed/, docs/scale-out.md). Built only when CMake finds MPI (SWIRL_WITH_MPI).
//
// Contract. Every rank calls it with the same options. What it writes, from rank 0 only: particles.NNNN.ply per
// frame (every rank's particles gathered and put in the scene's order, by global id, so a frame's file is the
// same whatever the rank count, up to round-off), fluid.NNNN.vdb and the previews built from those particles,
// bodies.csv (the bodies are the same on every rank), energy.csv (summed over the ranks), the summary
// (`--summary`) with `ranks` and the per-rank balance, and the progress line. Every rank writes its own
// checkpoints, OUT/rank<R>of<N>/checkpoint.<step>.swck. Scenes that name probes or anything the distributed step
// does not run yet (fluid/simulation.h) are refused before the first step, on every rank alike, with one message.
// A scene error is every rank's (each reads the scene); the run guards (fluid/step_guard.h) stop every rank at the
// same step, the rank holding the particle named giving the message (exit 5, or 3 for NaN); NaN also stops every
// rank at the frame it appears; an error that only one rank meets inside a step ends all of them (MPI_Abort) with
// its message, instead of leaving the others waiting.
#pragma once

#include "app/run/runner.h"

namespace swirl {

int runDistributedScene(const RunOptions& options);
// `mpirun -np N swirl resume OUT`: continues a run that N ranks checkpointed (rank R reads OUT/rank<R>of<N>/), from
// the newest step every rank has, bit for bit as the uninterrupted run on N ranks with the same threads.
int resumeDistributedRun(const ResumeOptions& options);

}  // namespace swirl
