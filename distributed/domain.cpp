#include "distributed/domain.h"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace swirl {

Domain::Domain(const Communicator& comm, const GridSpec& cells, std::string positionField)
    : comm_(comm), cells_(cells), positionField_(std::move(positionField)) {
    for (int a = 0; a < 3; ++a)
        if (cells_.dims[a] > (1 << 21)) throw std::invalid_argument("Domain: more than 2^21 cells along an axis");
    partition_ = MortonPartition::balanced({}, comm_.size());
    // With no weights yet every cell belongs to the last rank; rebalance before the first migrate.
}

double Domain::rebalance(const Vec3* x, std::size_t n, const double* weight) {
    // Local histogram of cell keys, then everyone's, merged: every rank computes the same cuts from it.
    std::map<std::uint64_t, double> local;
    for (std::size_t i = 0; i < n; ++i) local[mortonKeyOf(cells_, x[i])] += weight ? weight[i] : 1.0;
    std::vector<unsigned char> mine(local.size() * sizeof(CellWeight));
    std::size_t k = 0;
    for (const auto& [key, weight] : local) {
        const CellWeight c{key, weight};
        std::memcpy(mine.data() + (k++) * sizeof(CellWeight), &c, sizeof(CellWeight));
    }
    const std::vector<unsigned char> all = comm_.allGatherBytes(mine);
    std::map<std::uint64_t, double> merged;  // summed in rank order: the same doubles on every rank
    for (std::size_t b = 0; b + sizeof(CellWeight) <= all.size(); b += sizeof(CellWeight)) {
        CellWeight c;
        std::memcpy(&c, all.data() + b, sizeof(CellWeight));
        merged[c.key] += c.weight;
    }
    std::vector<CellWeight> cells;
    cells.reserve(merged.size());
    for (const auto& [key, weight] : merged) cells.push_back({key, weight});
    partition_ = MortonPartition::balanced(cells, comm_.size());
    return partition_.imbalance(cells);
}

std::size_t Domain::migrate(ParticleStore& store) {
    const std::size_t n = store.size();
    const Vec3* x = store.get<Vec3>(positionField_).data();
    const int me = comm_.rank(), ranks = comm_.size();
    // Every persistent field, in name order (the same on every rank), packed per particle.
    std::vector<FieldBase*> fields;
    std::size_t recordBytes = 0;
    for (const std::string& name : store.fieldNames()) {
        FieldBase* f = store.find(name);
        if (!f->persistent()) continue;
        fields.push_back(f);
        recordBytes += f->elementBytes();
    }
    std::vector<std::vector<unsigned char>> send(static_cast<std::size_t>(ranks));
    std::vector<std::uint8_t> leaving(n, 0);
    std::size_t sent = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const int to = owner(x[i]);
        if (to == me) continue;
        leaving[i] = 1;
        ++sent;
        std::vector<unsigned char>& out = send[std::size_t(to)];
        std::size_t at = out.size();
        out.resize(at + recordBytes);
        for (FieldBase* f : fields) {
            const std::size_t e = f->elementBytes();
            std::memcpy(out.data() + at, static_cast<const unsigned char*>(f->rawData()) + i * e, e);
            at += e;
        }
    }
    std::vector<Index> scratch;
    store.removeFlagged(leaving.data(), scratch);
    const auto received = comm_.exchange(send);
    for (const auto& bytes : received) {
        if (bytes.size() % recordBytes != 0) throw std::logic_error("Domain::migrate: ranks hold different particle fields");
        const std::size_t count = bytes.size() / recordBytes, first = store.size();
        store.resize(first + count);
        std::size_t at = 0;
        for (std::size_t p = 0; p < count; ++p)
            for (FieldBase* f : fields) {
                const std::size_t e = f->elementBytes();
                std::memcpy(static_cast<unsigned char*>(f->rawData()) + (first + p) * e, bytes.data() + at, e);
                at += e;
            }
    }
    return sent;
}

void Domain::buildHalo(const ParticleStore& owned) {
    const Vec3* x = owned.get<Vec3>(positionField_).data();
    sendLists_.assign(std::size_t(comm_.size()), {});
    int ranks[27];
    for (std::size_t i = 0; i < owned.size(); ++i) {
        const int count = neighbourOwners(partition_, cells_, cells_.cellOf(x[i]), comm_.rank(), ranks);
        for (int k = 0; k < count; ++k) sendLists_[std::size_t(ranks[k])].push_back(Index(i));
    }
    refreshHalo(x, haloX_);
    stats_ = {};
    for (const auto& list : sendLists_) stats_.sentParticles += list.size();
    stats_.receivedParticles = haloX_.size();
    stats_.positionBytes = stats_.sentParticles * sizeof(Vec3);
}

}  // namespace swirl
