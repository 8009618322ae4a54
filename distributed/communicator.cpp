#include "distributed/communicator.h"

#include <mpi.h>

#include <cstdlib>
#include <stdexcept>

namespace swirl {

namespace {
void check(int code, const char* what) {
    if (code != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

// Byte counts as MPI's int counts and displacements (one message under 2 GiB).
std::vector<int> displacements(const std::vector<int>& counts) {
    std::vector<int> d(counts.size(), 0);
    long long total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) {
        d[r] = int(total);
        total += counts[r];
        if (total > 0x7fffffffLL) throw std::runtime_error("MPI: one exchange over 2 GiB");
    }
    return d;
}
}  // namespace

Communicator& Communicator::world() {
    static Communicator c;
    return c;
}

Communicator::Communicator() {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) {
        int provided = 0;
        check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Communicator::~Communicator() {
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (!finalised) MPI_Finalize();
}

void Communicator::abort(int exitCode) const {
    MPI_Abort(MPI_COMM_WORLD, exitCode);
    std::abort();  // MPI_Abort does not return; this keeps [[noreturn]] true if it did
}

double Communicator::sumInRankOrder(double value) const {
    std::vector<double> all(static_cast<std::size_t>(size_), 0.0);
    check(MPI_Allgather(&value, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, MPI_COMM_WORLD), "MPI_Allgather");
    double s = 0;
    for (double v : all) s += v;
    return s;
}

void Communicator::sumInRankOrder(double* values, int count) const {
    std::vector<double> all(static_cast<std::size_t>(size_) * std::size_t(count), 0.0);
    check(MPI_Allgather(values, count, MPI_DOUBLE, all.data(), count, MPI_DOUBLE, MPI_COMM_WORLD), "MPI_Allgather");
    for (int k = 0; k < count; ++k) {
        double s = 0;
        for (int r = 0; r < size_; ++r) s += all[std::size_t(r) * std::size_t(count) + std::size_t(k)];
        values[k] = s;
    }
}

std::uint64_t Communicator::sum(std::uint64_t value) const {
    std::uint64_t s = 0;
    check(MPI_Allreduce(&value, &s, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce");
    return s;
}

double Communicator::max(double value) const {
    double m = 0;
    check(MPI_Allreduce(&value, &m, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
    return m;
}

std::vector<std::uint64_t> Communicator::allGather(std::uint64_t value) const {
    std::vector<std::uint64_t> all(static_cast<std::size_t>(size_), 0);
    check(MPI_Allgather(&value, 1, MPI_UINT64_T, all.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD), "MPI_Allgather");
    return all;
}

std::vector<std::vector<unsigned char>> Communicator::exchange(const std::vector<std::vector<unsigned char>>& send) const {
    ExchangeBuffers b;
    exchange(send, b);
    std::vector<std::vector<unsigned char>> received(static_cast<std::size_t>(size_));
    for (std::size_t r = 0; r < received.size(); ++r)
        received[r].assign(b.in.begin() + b.recvDispl[r], b.in.begin() + b.recvDispl[r] + b.recvCounts[r]);
    return received;
}

void Communicator::exchange(const std::vector<std::vector<unsigned char>>& send, ExchangeBuffers& b) const {
    if (int(send.size()) != size_) throw std::logic_error("Communicator::exchange: one buffer per rank");
    const std::size_t ranks = std::size_t(size_);
    b.sendCounts.resize(ranks), b.recvCounts.resize(ranks), b.sendDispl.resize(ranks), b.recvDispl.resize(ranks);
    for (std::size_t r = 0; r < ranks; ++r) b.sendCounts[r] = int(send[r].size());
    check(MPI_Alltoall(b.sendCounts.data(), 1, MPI_INT, b.recvCounts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Alltoall");
    std::size_t out = 0, in = 0;
    for (std::size_t r = 0; r < ranks; ++r) {
        b.sendDispl[r] = int(out), b.recvDispl[r] = int(in);
        out += std::size_t(b.sendCounts[r]), in += std::size_t(b.recvCounts[r]);
    }
    b.out.resize(out);  // capacity kept between calls
    b.in.resize(in);
    for (std::size_t r = 0; r < ranks; ++r) std::copy(send[r].begin(), send[r].end(), b.out.begin() + b.sendDispl[r]);
    exchangeInto(b.out.data(), b.sendCounts.data(), b.sendDispl.data(), b.in.data(), b.recvCounts.data(), b.recvDispl.data());
}

void Communicator::exchangeInto(const unsigned char* send, const int* sendCounts, const int* sendDispl, unsigned char* recv,
                                const int* recvCounts, const int* recvDispl) const {
    check(MPI_Alltoallv(send, sendCounts, sendDispl, MPI_BYTE, recv, recvCounts, recvDispl, MPI_BYTE, MPI_COMM_WORLD),
          "MPI_Alltoallv");
}

std::vector<unsigned char> Communicator::gatherBytes(const std::vector<unsigned char>& mine) const {
    const int count = int(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size_), 0);
    check(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
    std::vector<int> displ(static_cast<std::size_t>(size_), 0);
    std::vector<unsigned char> all;
    if (rank_ == 0) {
        displ = displacements(counts);
        all.resize(std::size_t(displ.back() + counts.back()));
    }
    check(MPI_Gatherv(mine.data(), count, MPI_BYTE, all.data(), counts.data(), displ.data(), MPI_BYTE, 0, MPI_COMM_WORLD),
          "MPI_Gatherv");
    return all;
}

std::vector<unsigned char> Communicator::allGatherBytes(const std::vector<unsigned char>& mine) const {
    const int count = int(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size_));
    check(MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    const std::vector<int> displ = displacements(counts);
    std::vector<unsigned char> all(std::size_t(displ.back() + counts.back()));
    check(MPI_Allgatherv(mine.data(), count, MPI_BYTE, all.data(), counts.data(), displ.data(), MPI_BYTE, MPI_COMM_WORLD),
          "MPI_Allgatherv");
    return all;
}

bool Communicator::anyRankFailed(bool failed, const std::string& message, int* failingRank, std::string* failingMessage) const {
    // The lowest failing rank (size_ if none), then its message broadcast from it.
    int mine = failed ? rank_ : size_, lowest = size_;
    check(MPI_Allreduce(&mine, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
    if (lowest == size_) return false;
    int length = rank_ == lowest ? int(message.size()) : 0;
    check(MPI_Bcast(&length, 1, MPI_INT, lowest, MPI_COMM_WORLD), "MPI_Bcast");
    std::string text = rank_ == lowest ? message : std::string(std::size_t(length), '\0');
    check(MPI_Bcast(text.data(), length, MPI_CHAR, lowest, MPI_COMM_WORLD), "MPI_Bcast");
    if (failingRank) *failingRank = lowest;
    if (failingMessage) *failingMessage = text;
    return true;
}

}  // namespace swirl
