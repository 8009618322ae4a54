// The MPI world as swirl uses it: one communicator, called from the thread that runs the step only
// (MPI_THREAD_FUNNELED; the TBB workers never call MPI), and reductions whose result does not depend on
// how MPI combines them.
//
// Contract. `Communicator::world()` initialises MPI on first use and finalises it at exit; a process started
// without mpirun is one rank. Every collective below must be called by all ranks in the same order.
// `sumInRankOrder` gathers one partial value per rank and adds them in rank order on every rank, so a run
// is bit-identical for a given rank count (MPI_Allreduce may combine in any order). `anyRankFailed` is how
// an error on one rank stops all of them at the same point instead of leaving the others waiting.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace swirl {

class Communicator {
public:
    static Communicator& world();

    int rank() const { return rank_; }
    int size() const { return size_; }

    // Σ over ranks of `value`, added in rank order (the same bits on every rank).
    double sumInRankOrder(double value) const;
    // values[k] = Σ over ranks of values[k], each added in rank order.
    void sumInRankOrder(double* values, int count) const;
    std::uint64_t sum(std::uint64_t value) const;
    double max(double value) const;
    // One value per rank, in rank order, on every rank.
    std::vector<std::uint64_t> allGather(std::uint64_t value) const;

    // Personalised all-to-all of bytes: send[r] goes to rank r; returns what each rank sent here, by rank.
    std::vector<std::vector<unsigned char>> exchange(const std::vector<std::vector<unsigned char>>& send) const;
    // The same into reusable buffers (nothing allocated once they have grown): afterwards `in` holds what every rank
    // sent here, concatenated in rank order, recvCounts[r] bytes from rank r at recvDispl[r].
    struct ExchangeBuffers {
        std::vector<int> sendCounts, recvCounts, sendDispl, recvDispl;
        std::vector<unsigned char> out, in;
    };
    void exchange(const std::vector<std::vector<unsigned char>>& send, ExchangeBuffers& buffers) const;
    // The same with the counts known on both sides and the buffers the caller's (nothing allocated): `sendCounts[r]`
    // bytes from send + sendDispl[r] go to rank r, which expects them; recvCounts[r] bytes from rank r land at
    // recv + recvDispl[r]. One MPI_Alltoallv.
    void exchangeInto(const unsigned char* send, const int* sendCounts, const int* sendDispl, unsigned char* recv,
                      const int* recvCounts, const int* recvDispl) const;
    // Everyone's bytes, concatenated in rank order, on rank 0 (empty on the others).
    std::vector<unsigned char> gatherBytes(const std::vector<unsigned char>& mine) const;
    // Everyone's bytes, concatenated in rank order, on every rank.
    std::vector<unsigned char> allGatherBytes(const std::vector<unsigned char>& mine) const;

    // True on every rank if `failed` is true on any: (rank of the lowest failing rank, its message) is kept.
    bool anyRankFailed(bool failed, const std::string& message, int* failingRank = nullptr, std::string* failingMessage = nullptr) const;

    // Ends every rank's process with `exitCode` (MPI_Abort): for an error only this rank has hit inside a step,
    // where the others would otherwise wait in the next collective forever.
    [[noreturn]] void abort(int exitCode) const;

    Communicator(const Communicator&) = delete;
    Communicator& operator=(const Communicator&) = delete;

private:
    Communicator();
    ~Communicator();
    int rank_ = 0;
    int size_ = 1;
};

}  // namespace swirl
