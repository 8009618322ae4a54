#include "app/run/checkpoint.h"

#include "app/output/file_util.h"
#include "fluid/checksum.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#ifndef SWIRL_VERSION
#define SWIRL_VERSION "unknown"
#endif

namespace swirl {

namespace {

constexpr char kMagic[8] = {'S', 'W', 'I', 'R', 'L', 'C', 'K', 'P'};
constexpr std::size_t kPreamble = sizeof kMagic + sizeof(std::uint32_t) + sizeof(std::uint64_t);

class Writer {
public:
    std::string out;
    void bytes(const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); }
    template <class T>
    void pod(const T& v) {
        static_assert(std::is_trivially_copyable<T>::value, "plain values only");
        bytes(&v, sizeof v);
    }
    void u64(std::uint64_t v) { pod(v); }
    void f64(double v) { pod(v); }
    void str(const std::string& s) {
        u64(s.size());
        bytes(s.data(), s.size());
    }
    void doubles(const std::vector<double>& v) {
        u64(v.size());
        bytes(v.data(), v.size() * sizeof(double));
    }
};

class Reader {
public:
    Reader(const std::string& b, std::size_t at, const std::string& path) : b_(b), at_(at), path_(path) {}
    const char* bytes(std::size_t n) {
        if (n > b_.size() - at_) throw CheckpointError(path_ + ": truncated checkpoint (a record runs past the end)");
        const char* p = b_.data() + at_;
        at_ += n;
        return p;
    }
    template <class T>
    T pod() {
        T v;
        std::memcpy(static_cast<void*>(&v), bytes(sizeof v), sizeof v);
        return v;
    }
    std::uint64_t u64() { return pod<std::uint64_t>(); }
    double f64() { return pod<double>(); }
    std::string str() {
        const std::uint64_t n = u64();
        const char* p = bytes(n);
        return std::string(p, n);
    }
    std::vector<double> doubles() {
        const std::uint64_t n = u64();
        if (n > (b_.size() - at_) / sizeof(double)) bytes(b_.size());  // throws: truncated
        std::vector<double> v(n);
        const char* src = bytes(n * sizeof(double));
        if (n) std::memcpy(v.data(), src, n * sizeof(double));  // an empty vector's data() may be null (UBSan)
        return v;
    }
    std::size_t at() const { return at_; }

private:
    const std::string& b_;
    std::size_t at_;
    const std::string& path_;
};

// Every persistent field of the first `count` particles, by name (the store's map order), with its element size and
// raw values.
void writeStore(Writer& w, const ParticleStore& store, std::size_t count) {
    w.u64(count);
    std::vector<const FieldBase*> fields;
    for (const std::string& name : store.fieldNames())
        if (store.find(name)->persistent()) fields.push_back(store.find(name));
    w.u64(fields.size());
    for (const FieldBase* f : fields) {
        w.str(f->name());
        w.u64(f->elementBytes());
        w.bytes(f->rawData(), count * f->elementBytes());
    }
}

void readStore(Reader& r, ParticleStore& store, const char* which, bool resizable, const std::string& path) {
    const std::uint64_t n = r.u64();
    if (!resizable && n != store.size())
        throw CheckpointError(path + ": the checkpoint has " + std::to_string(n) + " " + which +
                              " particles, the scene " + std::to_string(store.size()) + ": it was written for another scene");
    std::vector<std::string> expected;
    for (const std::string& name : store.fieldNames())
        if (store.find(name)->persistent()) expected.push_back(name);
    const std::uint64_t count = r.u64();
    if (count != expected.size())
        throw CheckpointError(path + ": the checkpoint has " + std::to_string(count) + " " + which + " fields, the scene " +
                              std::to_string(expected.size()) + ": it was written for another scene");
    if (n > (1ull << 40)) throw CheckpointError(path + ": corrupt particle count");
    store.resize(n);
    for (std::uint64_t k = 0; k < count; ++k) {
        const std::string name = r.str();
        const std::uint64_t elem = r.u64();
        FieldBase* f = store.find(name);
        if (!f || !f->persistent() || f->elementBytes() != elem)
            throw CheckpointError(path + ": " + which + " field '" + name + "' of the checkpoint is not in the scene: it was "
                                  "written for another scene");
        const char* src = r.bytes(n * elem);
        if (n) std::memcpy(f->rawData(), src, n * elem);  // an empty field's storage may be null (UBSan)
    }
}

void writeStats(Writer& w, const RunStatistics& s) {
    w.pod(s.steps);
    w.pod(s.pressureIterationsSum);
    w.pod(s.divergenceIterationsSum);
    w.pod(s.pressureIterationsMax);
    w.pod(s.divergenceIterationsMax);
    w.f64(s.densityErrorSum);
    w.f64(s.densityErrorMax);
    w.f64(s.divergenceErrorSum);
    w.f64(s.divergenceErrorMax);
    w.pod(s.pressureCappedSteps);
    w.pod(s.divergenceCappedSteps);
    w.pod(s.cgFallbackSteps);
    w.pod(s.limitedCompressionSteps);
    w.f64(s.minDt);
    w.f64(s.maxDt);
}

RunStatistics readStats(Reader& r) {
    RunStatistics s;
    s.steps = r.pod<long>();
    s.pressureIterationsSum = r.pod<long>();
    s.divergenceIterationsSum = r.pod<long>();
    s.pressureIterationsMax = r.pod<int>();
    s.divergenceIterationsMax = r.pod<int>();
    s.densityErrorSum = r.f64();
    s.densityErrorMax = r.f64();
    s.divergenceErrorSum = r.f64();
    s.divergenceErrorMax = r.f64();
    s.pressureCappedSteps = r.pod<long>();
    s.divergenceCappedSteps = r.pod<long>();
    s.cgFallbackSteps = r.pod<long>();
    s.limitedCompressionSteps = r.pod<long>();
    s.minDt = r.f64();
    s.maxDt = r.f64();
    return s;
}

void writeState(Writer& w, const SimulationState& s) {
    w.f64(s.time);
    w.f64(s.dt);
    w.pod(s.steps);
    w.u64(s.emitted);
    w.u64(s.removed);
    w.pod(std::uint8_t(s.boundaryMoved));
    w.f64(s.divergenceDt);
    w.f64(s.boundaryWork);
    const StepReport& r = s.lastStep;
    w.f64(r.dt);
    w.pod(r.pressureIterations);
    w.pod(r.divergenceIterations);
    w.f64(r.densityErrorPercent);
    w.f64(r.divergenceErrorPercent);
    w.pod(std::uint8_t(r.pressureCapped));
    w.pod(std::uint8_t(r.divergenceCapped));
    w.pod(std::uint8_t(r.pressureFellBack));
    w.pod(std::uint8_t(r.divergenceFellBack));
    w.u64(r.limitedCompressions);
    w.f64(r.maxSpeed);
}

SimulationState readState(Reader& r) {
    SimulationState s;
    s.time = r.f64();
    s.dt = r.f64();
    s.steps = r.pod<long>();
    s.emitted = r.u64();
    s.removed = r.u64();
    s.boundaryMoved = r.pod<std::uint8_t>() != 0;
    s.divergenceDt = r.f64();
    s.boundaryWork = r.f64();
    StepReport& p = s.lastStep;
    p.dt = r.f64();
    p.pressureIterations = r.pod<int>();
    p.divergenceIterations = r.pod<int>();
    p.densityErrorPercent = r.f64();
    p.divergenceErrorPercent = r.f64();
    p.pressureCapped = r.pod<std::uint8_t>() != 0;
    p.divergenceCapped = r.pod<std::uint8_t>() != 0;
    p.pressureFellBack = r.pod<std::uint8_t>() != 0;
    p.divergenceFellBack = r.pod<std::uint8_t>() != 0;
    p.limitedCompressions = r.u64();
    p.maxSpeed = r.f64();
    return s;
}

}  // namespace

const char* swirlVersion() { return SWIRL_VERSION; }

std::uint64_t sceneHash(const Json& resolved) {
    const std::string text = resolved.dump();
    return fnv1a(text.data(), text.size());
}

static std::size_t storeBytes(const ParticleStore& store) {
    std::size_t n = 0;
    for (const std::string& name : store.fieldNames())
        if (store.find(name)->persistent()) n += store.size() * store.find(name)->elementBytes() + name.size() + 16;
    return n;
}

std::string encodeCheckpoint(const CheckpointHeader& h, const RunProgress& p, const Simulation& sim) {
    Writer w;
    std::size_t tiles = 0;
    for (const Image& im : p.thumbnails) tiles += im.rgb.size() + 16;
    w.out.reserve(storeBytes(sim.fluid()) + storeBytes(sim.boundary()) + p.bodiesCsv.size() + tiles + 65536);
    w.bytes(kMagic, sizeof kMagic);
    w.pod(h.format);
    w.u64(0);  // payload size, patched below
    w.str(h.version);
    w.u64(h.sceneHash);
    w.pod(std::int32_t(h.threads));
    w.str(p.run.dump());
    w.pod(std::int32_t(p.frame));
    writeStats(w, p.stats);
    w.doubles(p.guard);
    w.f64(p.wallSeconds);
    w.u64(p.timers.size());
    for (const StageTimer::Stage& t : p.timers) {
        w.str(t.name);
        w.f64(t.seconds);
        w.pod(t.calls);
    }
    w.str(p.bodiesCsv);
    w.u64(p.thumbnails.size());
    for (const Image& im : p.thumbnails) {
        w.pod(std::int32_t(im.width));
        w.pod(std::int32_t(im.height));
        w.u64(im.rgb.size());
        w.bytes(im.rgb.data(), im.rgb.size());
    }
    // The simulation.
    writeState(w, sim.saveState());
    writeStore(w, sim.fluid(), sim.ownedCount());  // distributed: this process's owned particles, not the halo
    writeStore(w, sim.boundary(), sim.boundary().size());
    w.u64(sim.effects().size());
    for (const auto& e : sim.effects()) {
        w.str(e->name());
        w.doubles(e->saveState());
    }
    const std::uint64_t payload = w.out.size() - kPreamble;
    std::memcpy(&w.out[sizeof kMagic + sizeof(std::uint32_t)], &payload, sizeof payload);
    w.u64(fnv1a(w.out.data(), w.out.size()));
    return std::move(w.out);
}

CheckpointFile decodeCheckpoint(std::string bytes, const std::string& path) {
    CheckpointFile f;
    f.path = path;
    f.bytes = std::move(bytes);
    const std::string& b = f.bytes;
    if (b.size() < sizeof kMagic || std::memcmp(b.data(), kMagic, sizeof kMagic) != 0)
        throw CheckpointError(path + ": not a swirl checkpoint (no SWIRLCKP header)");
    Reader r(b, sizeof kMagic, path);
    if (b.size() < kPreamble) throw CheckpointError(path + ": truncated checkpoint (" + std::to_string(b.size()) + " bytes)");
    f.header.format = r.pod<std::uint32_t>();
    if (f.header.format != kCheckpointFormat)
        throw CheckpointError(path + ": checkpoint format " + std::to_string(f.header.format) + ", this swirl (" +
                              swirlVersion() + ") reads format " + std::to_string(kCheckpointFormat));
    const std::uint64_t payload = r.u64();
    const std::uint64_t expected = kPreamble + payload + sizeof(std::uint64_t);
    if (payload > b.size() || b.size() != expected)
        throw CheckpointError(path + ": truncated or damaged checkpoint: " + std::to_string(b.size()) + " bytes, its header says " +
                              std::to_string(expected));
    std::uint64_t stored;
    std::memcpy(&stored, b.data() + b.size() - sizeof stored, sizeof stored);
    if (fnv1a(b.data(), b.size() - sizeof stored) != stored)
        throw CheckpointError(path + ": corrupt checkpoint (checksum mismatch)");
    f.header.version = r.str();
    if (f.header.version != swirlVersion())
        throw CheckpointError(path + ": checkpoint written by swirl " + f.header.version + ", this is swirl " + swirlVersion() +
                              "; resume it with the version that wrote it (bit-identical continuation needs the same binary)");
    f.header.sceneHash = r.u64();
    f.header.threads = r.pod<std::int32_t>();
    try {
        f.progress.run = Json::parse(r.str());
    } catch (const Json::parse_error& e) {
        throw CheckpointError(path + ": corrupt run record: " + e.what());
    }
    RunProgress& p = f.progress;
    p.frame = r.pod<std::int32_t>();
    p.stats = readStats(r);
    p.guard = r.doubles();
    p.wallSeconds = r.f64();
    const std::uint64_t timers = r.u64();
    for (std::uint64_t k = 0; k < timers; ++k) {
        StageTimer::Stage t;
        t.name = r.str();
        t.seconds = r.f64();
        t.calls = r.pod<long>();
        p.timers.push_back(t);
    }
    p.bodiesCsv = r.str();
    const std::uint64_t tiles = r.u64();
    for (std::uint64_t k = 0; k < tiles; ++k) {
        Image im;
        im.width = r.pod<std::int32_t>();
        im.height = r.pod<std::int32_t>();
        const std::uint64_t n = r.u64();
        const char* px = r.bytes(n);
        im.rgb.assign(px, px + n);
        p.thumbnails.push_back(std::move(im));
    }
    f.simulationAt = r.at();
    const SimulationState s = readState(r);
    f.step = s.steps;
    f.time = s.time;
    return f;
}

CheckpointFile readCheckpoint(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw CheckpointError(path + ": cannot open the checkpoint");
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw CheckpointError(path + ": cannot read the checkpoint");
    return decodeCheckpoint(ss.str(), path);
}

void restoreSimulation(const CheckpointFile& f, Simulation& sim) {
    Reader r(f.bytes, f.simulationAt, f.path);
    const SimulationState state = readState(r);
    readStore(r, sim.fluid(), "fluid", true, f.path);
    readStore(r, sim.boundary(), "boundary", false, f.path);
    const std::uint64_t effects = r.u64();
    if (effects != sim.effects().size())
        throw CheckpointError(f.path + ": the checkpoint has " + std::to_string(effects) + " effects, the scene " +
                              std::to_string(sim.effects().size()) + ": it was written for another scene");
    for (const auto& e : sim.effects()) {
        const std::string name = r.str();
        if (name != e->name())
            throw CheckpointError(f.path + ": the checkpoint's effect '" + name + "' is '" + e->name() +
                                  "' in the scene: it was written for another scene");
        try {
            e->restoreState(r.doubles());
        } catch (const std::invalid_argument& err) {
            throw CheckpointError(f.path + ": " + err.what());
        }
    }
    if (r.at() != f.bytes.size() - sizeof(std::uint64_t))
        throw CheckpointError(f.path + ": the checkpoint has data past the simulation's state");
    sim.restoreState(state);
}

std::string checkpointPath(const std::string& dir, long step) {
    char name[48];
    std::snprintf(name, sizeof name, "checkpoint.%09ld.swck", step);
    return (std::filesystem::path(dir) / name).string();
}

namespace {
std::string absolutePath(const std::string& p) {
    return p.empty() ? p : std::filesystem::absolute(p).lexically_normal().string();
}
}  // namespace

Json encodeRunRecord(const RunRecord& r) {
    return {{"scene", absolutePath(r.scenePath)},
            {"overrides", r.overrides},
            {"end_time", r.endTime},
            {"summary", absolutePath(r.summaryPath)},
            {"checkpoint_every", r.checkpointEvery}};
}

RunRecord decodeRunRecord(const CheckpointFile& file, const std::string& scenePath) {
    const Json& rec = file.progress.run;
    if (!rec.contains("scene") || !rec.contains("overrides") || !rec.contains("end_time"))
        throw CheckpointError(file.path + ": the checkpoint's run record is incomplete");
    RunRecord r;
    r.scenePath = scenePath.empty() ? rec["scene"].get<std::string>() : scenePath;
    r.overrides = rec["overrides"].get<std::vector<std::string>>();
    r.endTime = rec["end_time"].get<double>();
    r.summaryPath = rec.value("summary", std::string());
    r.checkpointEvery = rec.value("checkpoint_every", 0L);
    return r;
}

void checkSceneMatches(const CheckpointFile& file, const Json& resolved, const std::string& scenePath) {
    if (sceneHash(resolved) != file.header.sceneHash)
        throw CheckpointError(file.path + ": written for another scene: " + scenePath +
                              " (with the recorded --set overrides) does not resolve to the scene the checkpoint was "
                              "written with (it or a file it names changed, or it is another scene)");
}

std::string writeCheckpointFile(const std::string& dir, long step, const std::string& bytes) {
    ensureWritableDirectory(dir);
    const std::string path = checkpointPath(dir, step);
    writeFileAtomically(path, bytes);
    std::vector<std::filesystem::path> all;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("checkpoint.", 0) == 0 && e.path().extension() == ".swck") all.push_back(e.path());
    }
    std::sort(all.begin(), all.end());  // zero-padded steps: name order is step order
    for (std::size_t k = 0; k + 2 < all.size(); ++k) {
        std::error_code ec;
        std::filesystem::remove(all[k], ec);
    }
    return path;
}

std::string findCheckpoint(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) return path;
    if (!std::filesystem::is_directory(path, ec))
        throw CheckpointError(path + ": no such checkpoint file or output directory");
    std::string newest;
    for (const auto& e : std::filesystem::directory_iterator(path, ec)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("checkpoint.", 0) == 0 && e.path().extension() == ".swck" && e.path().string() > newest)
            newest = e.path().string();
    }
    if (newest.empty()) throw CheckpointError(path + ": no checkpoint.*.swck in this directory");
    return newest;
}

}  // namespace swirl
