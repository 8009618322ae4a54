// The checks of the mpirun test programs (tests/mpi): every rank learns whether any rank failed a check, so all
// ranks print and exit alike; rank 0 prints "ok: …" or "FAIL (rank R): …".
#pragma once

#include "distributed/communicator.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string>

namespace swirl::test {

inline int& mpiFailures() {
    static int failures = 0;
    return failures;
}

// The machine's cores shared between the ranks (mpirun --oversubscribe starts more ranks than cores here), for as
// long as the returned object lives.
inline tbb::global_control coresPerRank(const Communicator& comm) {
    return tbb::global_control(tbb::global_control::max_allowed_parallelism,
                               std::size_t(std::max(1, tbb::info::default_concurrency() / comm.size())));
}

// The scene file a test program is given as its one argument; exits with a usage line without one.
inline std::string sceneArgument(int argc, char** argv, const char* program) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s SCENE.json\n", program);
        std::exit(2);
    }
    return argv[1];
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
