// SIGINT and SIGTERM stop a run after the current step, with a checkpoint: a StopSignals installs the handler for
// as long as it lives (the run), and the loop reads stopSignal() between steps. SA_RESETHAND: a second Ctrl-C while
// the checkpoint is written kills the process at once.
#pragma once

#include <csignal>

namespace swirl {

// The signal that asked the run to stop (0: none); set by the handler.
inline volatile std::sig_atomic_t& stopSignal() {
    static volatile std::sig_atomic_t signal = 0;
    return signal;
}

extern "C" inline void swirlOnStopSignal(int signal) { stopSignal() = signal; }

struct StopSignals {
    struct sigaction oldInt {}, oldTerm {};
    StopSignals() {
        stopSignal() = 0;
        struct sigaction sa {};
        sa.sa_handler = swirlOnStopSignal;
        sigemptyset(&sa.sa_mask);
        sa.sa_flags = SA_RESETHAND;
        sigaction(SIGINT, &sa, &oldInt);
        sigaction(SIGTERM, &sa, &oldTerm);
    }
    ~StopSignals() {
        sigaction(SIGINT, &oldInt, nullptr);
        sigaction(SIGTERM, &oldTerm, nullptr);
    }
    StopSignals(const StopSignals&) = delete;
    StopSignals& operator=(const StopSignals&) = delete;
};

}  // namespace swirl
