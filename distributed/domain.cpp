#include "distributed/domain.h"

#include "fluid/parallel.h"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace swirl {

namespace {
// Every persistent field of a store, in name order (the same on every rank), into `fields`; returns their bytes per
// particle.
std::size_t persistentFields(ParticleStore& store, std::vector<FieldBase*>& fields) {
    fields.clear();
    std::size_t recordBytes = 0;
    for (const std::string& name : store.fieldNames()) {
        FieldBase* f = store.find(name);
        if (!f->persistent()) continue;
        fields.push_back(f);
        recordBytes += f->elementBytes();
    }
    return recordBytes;
}

void packRecord(const std::vector<FieldBase*>& fields, std::size_t i, std::size_t recordBytes, std::vector<unsigned char>& out) {
    std::size_t at = out.size();
    out.resize(at + recordBytes);
    for (FieldBase* f : fields) {
        const std::size_t e = f->elementBytes();
        std::memcpy(out.data() + at, static_cast<const unsigned char*>(f->rawData()) + i * e, e);
        at += e;
    }
}

// Appends the records every rank sent (concatenated in rank order, as Communicator::exchange leaves them).
void appendRecords(ParticleStore& store, const std::vector<FieldBase*>& fields, std::size_t recordBytes,
                   const Communicator::ExchangeBuffers& received) {
    const std::vector<unsigned char>& bytes = received.in;
    if (recordBytes == 0 || bytes.size() % recordBytes != 0) throw std::logic_error("Domain: ranks hold different particle fields");
    for (int count : received.recvCounts)
        if (count % int(recordBytes) != 0) throw std::logic_error("Domain: ranks hold different particle fields");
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
}  // namespace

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
    const std::size_t recordBytes = persistentFields(store, fields_);
    const std::vector<FieldBase*>& fields = fields_;
    std::vector<std::vector<unsigned char>>& send = records_;  // per rank, cleared: their capacity stays
    send.resize(static_cast<std::size_t>(ranks));
    for (auto& buffer : send) buffer.clear();
    // Each particle's owner in parallel (a step moves few across a cut), then the leavers packed in order.
    destination_.resize(n);
    forEachChunk(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) destination_[i] = owner(x[i]);
    });
    leaving_.assign(n, 0);
    std::size_t sent = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const int to = destination_[i];
        if (to == me) continue;
        leaving_[i] = 1;
        ++sent;
        packRecord(fields, i, recordBytes, send[std::size_t(to)]);
    }
    if (sent) store.removeFlagged(leaving_.data(), removeScratch_);
    comm_.exchange(send, exchange_);
    appendRecords(store, fields, recordBytes, exchange_);
    return sent;
}

void Domain::buildSendLists(const Vec3* x, std::size_t n) {
    const int ranks = comm_.size(), me = comm_.rank();
    sendLists_.resize(static_cast<std::size_t>(ranks));
    for (auto& list : sendLists_) list.clear();
    if (ranks > 1 && ranks <= 64) {
        // Per particle, the ranks it goes to as a bit mask, in parallel; consecutive particles in one cell (the
        // store is sorted along the curve) reuse their cell's mask. Then the lists, in particle order.
        destinations_.resize(n);
        forEachChunk(n, [&](std::size_t b, std::size_t e) {
            std::array<int, 3> last{-1, -1, -1};
            std::uint64_t mask = 0;
            int owners[27];
            for (std::size_t i = b; i < e; ++i) {
                const auto cell = cells_.cellOf(x[i]);
                if (cell != last) {
                    mask = 0;
                    const int count = neighbourOwners(partition_, cells_, cell, me, owners);
                    for (int k = 0; k < count; ++k) mask |= std::uint64_t(1) << owners[k];
                    last = cell;
                }
                destinations_[i] = mask;
            }
        });
        for (std::size_t i = 0; i < n; ++i)
            for (std::uint64_t m = destinations_[i]; m; m &= m - 1) sendLists_[std::size_t(__builtin_ctzll(m))].push_back(Index(i));
    } else if (ranks > 64) {
        int owners[27];
        for (std::size_t i = 0; i < n; ++i) {
            const int count = neighbourOwners(partition_, cells_, cells_.cellOf(x[i]), me, owners);
            for (int k = 0; k < count; ++k) sendLists_[std::size_t(owners[k])].push_back(Index(i));
        }
    }
    stats_ = {};
    for (const auto& list : sendLists_) stats_.sentParticles += list.size();
    stats_.positionBytes = stats_.sentParticles * sizeof(Vec3);
}

void Domain::buildHalo(const ParticleStore& owned) {
    const Vec3* x = owned.get<Vec3>(positionField_).data();
    buildSendLists(x, owned.size());
    refreshHalo(x, haloX_);
    stats_.receivedParticles = haloX_.size();
}

void Domain::appendHalo(ParticleStore& store) {
    const std::size_t owned = store.size();
    buildSendLists(store.get<Vec3>(positionField_).data(), owned);
    const std::size_t recordBytes = persistentFields(store, fields_);
    std::vector<std::vector<unsigned char>>& send = records_;  // per rank, cleared: their capacity stays
    send.resize(sendLists_.size());
    for (std::size_t r = 0; r < sendLists_.size(); ++r) {
        send[r].clear();
        for (Index i : sendLists_[r]) packRecord(fields_, i, recordBytes, send[r]);
    }
    comm_.exchange(send, exchange_);
    haloFrom_.resize(send.size());
    for (std::size_t r = 0; r < send.size(); ++r)
        haloFrom_[r] = recordBytes ? std::size_t(exchange_.recvCounts[r]) / recordBytes : 0;
    appendRecords(store, fields_, recordBytes, exchange_);
    stats_.receivedParticles = store.size() - owned;
    haloX_.clear();
}

// The counts are known on both sides since appendHalo (the send lists here, the halo's share of each rank there) and
// the halo lies in the store by source rank: one all-to-all straight into it, from a packing buffer that only
// grows, so a refresh inside a step allocates nothing once the halo has reached its size.
void Domain::refreshHalo(void* values, std::size_t elementBytes, std::size_t haloBegin) const {
    const std::size_t ranks = sendLists_.size();
    if (haloFrom_.size() != ranks) throw std::logic_error("Domain::refreshHalo before appendHalo");
    sendCounts_.resize(ranks), sendDispl_.resize(ranks), recvCounts_.resize(ranks), recvDispl_.resize(ranks);
    std::size_t sendTotal = 0, recvTotal = 0;
    for (std::size_t r = 0; r < ranks; ++r) {
        sendCounts_[r] = int(sendLists_[r].size() * elementBytes), sendDispl_[r] = int(sendTotal);
        recvCounts_[r] = int(haloFrom_[r] * elementBytes), recvDispl_[r] = int(recvTotal);
        sendTotal += std::size_t(sendCounts_[r]), recvTotal += std::size_t(recvCounts_[r]);
    }
    if (packed_.size() < sendTotal) packed_.resize(sendTotal);
    const unsigned char* in = static_cast<const unsigned char*>(values);
    for (std::size_t r = 0; r < ranks; ++r) {
        unsigned char* to = packed_.data() + sendDispl_[r];
        for (std::size_t k = 0; k < sendLists_[r].size(); ++k)
            std::memcpy(to + k * elementBytes, in + std::size_t(sendLists_[r][k]) * elementBytes, elementBytes);
    }
    comm_.exchangeInto(packed_.data(), sendCounts_.data(), sendDispl_.data(),
                       static_cast<unsigned char*>(values) + haloBegin * elementBytes, recvCounts_.data(), recvDispl_.data());
}

}  // namespace swirl
