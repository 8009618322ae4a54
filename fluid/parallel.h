// Deterministic data-parallel helpers.
//
// Work is split into fixed chunks of `kChunk` particles, independent of the number of threads, and
// reductions combine per-chunk partial results in chunk order. Per-particle results never depend on the
// schedule, so a run is bit-identical for the same binary and input whatever TBB decides; the partial
// buffers are owned by the caller and reused, so a step does not allocate.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace swirl {

constexpr std::size_t kChunk = 512;

inline std::size_t chunkCount(std::size_t n) { return (n + kChunk - 1) / kChunk; }

// f(begin, end) over fixed chunks of [0, n).
template <class F>
void forEachChunk(std::size_t n, F&& f) {
    const std::size_t chunks = chunkCount(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t c = r.begin(); c != r.end(); ++c) {
                              const std::size_t b = c * kChunk;
                              f(b, std::min(n, b + kChunk));
                          }
                      },
                      tbb::simple_partitioner());
}

// f(i) for every i in [0, n).
template <class F>
void forEachParticle(std::size_t n, F&& f) {
    forEachChunk(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) f(i);
    });
}

// Reusable per-chunk partials for deterministic reductions.
template <class T>
class ChunkReducer {
public:
    // Sum of f(i) over [0, n), combined in chunk order.
    template <class F>
    T sum(std::size_t n, F&& f) {
        prepare(n);
        forEachChunkIndexed(n, [&](std::size_t c, std::size_t b, std::size_t e) {
            T s{};
            for (std::size_t i = b; i < e; ++i) s += f(i);
            partials_[c] = s;
        });
        T total{};
        for (std::size_t c = 0; c < chunkCount(n); ++c) total += partials_[c];
        return total;
    }

    // Maximum of f(i) over [0, n) (init if n = 0).
    template <class F>
    T max(std::size_t n, T init, F&& f) {
        prepare(n);
        forEachChunkIndexed(n, [&](std::size_t c, std::size_t b, std::size_t e) {
            T m = init;
            for (std::size_t i = b; i < e; ++i) m = std::max(m, f(i));
            partials_[c] = m;
        });
        T total = init;
        for (std::size_t c = 0; c < chunkCount(n); ++c) total = std::max(total, partials_[c]);
        return total;
    }

private:
    void prepare(std::size_t n) {
        if (partials_.size() < chunkCount(n)) partials_.resize(chunkCount(n));
    }
    template <class F>
    static void forEachChunkIndexed(std::size_t n, F&& f) {
        const std::size_t chunks = chunkCount(n);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t c = r.begin(); c != r.end(); ++c) {
                                  const std::size_t b = c * kChunk;
                                  f(c, b, std::min(n, b + kChunk));
                              }
                          },
                          tbb::simple_partitioner());
    }
    std::vector<T> partials_;
};

}  // namespace swirl
