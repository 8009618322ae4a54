#include "fluid/particle_store.h"

#include <algorithm>

namespace swirl {

void ParticleStore::resize(std::size_t n) {
    size_ = n;
    for (auto& [name, field] : fields_) field->resize(n);
}

void ParticleStore::reserve(std::size_t n) {
    reserved_ = std::max(reserved_, n);
    for (auto& [name, field] : fields_) field->reserve(n);
}

void ParticleStore::removeFlagged(const std::uint8_t* remove, std::vector<Index>& order) {
    order.clear();
    for (std::size_t i = 0; i < size_; ++i)
        if (!remove[i]) order.push_back(Index(i));
    const std::size_t kept = order.size();
    if (kept == size_) return;
    for (std::size_t i = 0; i < size_; ++i)
        if (remove[i]) order.push_back(Index(i));
    permute(order);
    resize(kept);
}

void ParticleStore::permute(const std::vector<Index>& order) {
    if (order.size() != size_) throw std::logic_error("ParticleStore::permute: order has the wrong size");
    std::size_t maxBytes = 0;
    for (auto& [name, field] : fields_) maxBytes = std::max(maxBytes, field->elementBytes());
    // Aligned for any field type; grows once, then reused by every later sort.
    const std::size_t need = maxBytes * size_ + 16;
    if (permuteScratch_.size() < need) permuteScratch_.resize(need);
    unsigned char* scratch = permuteScratch_.data();
    scratch += (16 - reinterpret_cast<std::uintptr_t>(scratch) % 16) % 16;
    for (auto& [name, field] : fields_)
        if (field->persistent()) field->permute(order.data(), size_, scratch);
}

std::vector<std::string> ParticleStore::fieldNames() const {
    std::vector<std::string> names;
    for (auto& [name, field] : fields_) names.push_back(name);
    return names;
}

std::size_t ParticleStore::memoryBytes() const {
    std::size_t bytes = permuteScratch_.capacity();
    for (auto& [name, field] : fields_) bytes += field->capacityBytes();
    return bytes;
}

}  // namespace swirl
