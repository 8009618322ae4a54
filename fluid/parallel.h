// Deterministic data-parallel helpers.
//
// Work is split into fixed chunks of `kChunk` particles, independent of the number of threads, and
// reductions combine per-chunk partial results in chunk order. Per-particle results never depend on the
// schedule, so a run is bit-identical for the same binary and input whatever TBB decides; the partial
// buffers are owned by the caller and reused, so a step does not allocate.
//
// Every parallel loop of the fluid layer goes through parallelChunks. In a ThreadSanitizer build
// (SWIRL_THREADS_BACKEND, set by CMake for SWIRL_SANITIZE=thread) it runs the chunks on plain std::threads
// that it starts and joins, which TSan sees, instead of TBB's workers, whose hand-offs happen inside the
// uninstrumented libtbb and would be reported as races on every loop. The chunks still run concurrently on
// several threads, so a race between two chunks of one of our loops is what TSan reports.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <vector>
#ifdef SWIRL_THREADS_BACKEND
#include <atomic>
#include <thread>
#endif

namespace swirl {

constexpr std::size_t kChunk = 512;

inline std::size_t chunkCount(std::size_t n) { return (n + kChunk - 1) / kChunk; }

// body(c) for every chunk index c in [0, chunks), in parallel.
template <class F>
void parallelChunks(std::size_t chunks, F&& body) {
#ifdef SWIRL_THREADS_BACKEND
    const std::size_t workers = std::min<std::size_t>(chunks, 4);
    if (workers <= 1) {
        for (std::size_t c = 0; c < chunks; ++c) body(c);
        return;
    }
    std::atomic<std::size_t> next{0};
    std::vector<std::thread> pool;
    for (std::size_t w = 0; w < workers; ++w)
        pool.emplace_back([&] {
            for (std::size_t c = next++; c < chunks; c = next++) body(c);
        });
    for (auto& t : pool) t.join();
#else
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t c = r.begin(); c != r.end(); ++c) body(c);
                      },
                      tbb::simple_partitioner());
#endif
}

// f(begin, end) over fixed chunks of [0, n).
template <class F>
void forEachChunk(std::size_t n, F&& f) {
    parallelChunks(chunkCount(n), [&](std::size_t c) {
        const std::size_t b = c * kChunk;
        f(b, std::min(n, b + kChunk));
    });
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

    // Sum of f(begin, end) over the fixed chunks of [0, n), combined in chunk order. For loops that treat a
    // chunk's particles together (two at a time); f sums its chunk in particle order to give sum()'s bits.
    template <class F>
    T sumChunks(std::size_t n, F&& f) {
        prepare(n);
        forEachChunkIndexed(n, [&](std::size_t c, std::size_t b, std::size_t e) { partials_[c] = f(b, e); });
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
        parallelChunks(chunkCount(n), [&](std::size_t c) {
            const std::size_t b = c * kChunk;
            f(c, b, std::min(n, b + kChunk));
        });
    }
    std::vector<T> partials_;
};

}  // namespace swirl
