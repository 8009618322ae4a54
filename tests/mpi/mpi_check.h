// The checks of the mpirun test programs (tests/mpi): every rank learns whether any rank failed a check, so all
// ranks print and exit alike; rank 0 prints "ok: …" or "FAIL (rank R): …".
#pragma once

#include "distributed/communicator.h"

#include <cstdio>
#include <string>

namespace swirl::test {

inline int& mpiFailures() {
    static int failures = 0;
    return failures;
}

inline void expect(const Communicator& comm, bool ok, const std::string& what) {
    int failing = -1;
    std::string message;
    if (comm.anyRankFailed(!ok, what, &failing, &message)) {
        if (comm.rank() == 0) std::printf("FAIL (rank %d): %s\n", failing, message.c_str());
        ++mpiFailures();
    } else if (comm.rank() == 0) {
        std::printf("ok: %s\n", what.c_str());
    }
}

}  // namespace swirl::test
