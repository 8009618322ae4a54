// Wall-clock time per named stage of the step, in the order stages were registered.
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace swirl {

class StageTimer {
public:
    using Id = std::size_t;

    Id add(const std::string& name) {
        for (Id i = 0; i < stages_.size(); ++i)
            if (stages_[i].name == name) return i;
        stages_.push_back({name, 0.0, 0});
        return stages_.size() - 1;
    }

    template <class F>
    void time(Id id, F&& f) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        record(id, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    void record(Id id, double seconds) {
        stages_[id].seconds += seconds;
        ++stages_[id].calls;
    }

    struct Stage {
        std::string name;
        double seconds;
        long calls;
    };
    const std::vector<Stage>& stages() const { return stages_; }
    double total() const {
        double s = 0;
        for (auto& st : stages_) s += st.seconds;
        return s;
    }
    // Takes back the totals of an earlier part of the run (checkpoints), matching stages by name.
    void restore(const std::vector<Stage>& saved) {
        for (const Stage& st : saved) {
            const Id id = add(st.name);
            stages_[id].seconds = st.seconds;
            stages_[id].calls = st.calls;
        }
    }
    void reset() {
        for (auto& st : stages_) st.seconds = 0, st.calls = 0;
    }

private:
    std::vector<Stage> stages_;
};

// Times consecutive stages of a computation: lap(name) adds the time since the last lap (or since construction)
// to stage `name` of `timer`. Without a timer it does nothing (not even read the clock).
class StageLaps {
public:
    explicit StageLaps(StageTimer* timer) : timer_(timer) {
        if (timer_) last_ = std::chrono::steady_clock::now();
    }
    void lap(const char* name) {
        if (!timer_) return;
        const auto t = std::chrono::steady_clock::now();
        timer_->record(timer_->add(name), std::chrono::duration<double>(t - last_).count());
        last_ = t;
    }

private:
    StageTimer* timer_;
    std::chrono::steady_clock::time_point last_;
};

}  // namespace swirl
