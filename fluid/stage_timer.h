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
        const auto t1 = std::chrono::steady_clock::now();
        stages_[id].seconds += std::chrono::duration<double>(t1 - t0).count();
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

}  // namespace swirl
