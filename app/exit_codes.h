// The process exit codes of every swirl command: a script or a render farm's job runner tells the causes
// apart by them (docs/outputs.md lists them for users).
#pragma once

namespace swirl {

constexpr int kExitSuccess = 0;
constexpr int kExitUsage = 1;        // no command given
constexpr int kExitBadInput = 2;     // bad scene, checkpoint, reference file, output directory or render plugin: nothing simulated
constexpr int kExitNonFinite = 3;    // the simulation produced NaN/Inf; the frames written so far are kept
constexpr int kExitWriteFailed = 4;  // an output could not be written
constexpr int kExitGuardStop = 5;    // a run-time guard (fluid/step_guard.h) stopped the run
constexpr int kExitValidationFailed = 6;  // `swirl sample`: an error against the reference exceeded its --max-* limit
constexpr int kExitSeveralRanks = 7;  // started as several MPI ranks (mpirun -np N > 1), which runs cannot use yet: nothing done
// A run stopped by a signal after writing its checkpoint: 128 + the signal's number, as a shell reports a
// process killed by it.
constexpr int kExitInterrupted = 130;  // SIGINT
constexpr int kExitTerminated = 143;   // SIGTERM

}  // namespace swirl
