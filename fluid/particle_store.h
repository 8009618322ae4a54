// Struct-of-arrays particle store.
//
// Every per-particle quantity is a named field, registered by whoever needs it: the core registers
// position, velocity, mass and density; DFSPH its factor and stiffnesses; an effect its own fields, and
// only when the scene names it. A field that nobody registered does not exist, so it costs no memory and
// no copy. `permute` re-orders every persistent field at once (after a space-filling-curve sort); scratch
// fields are resized but not permuted, since their content does not survive a stage.
//
// Field objects have stable addresses for the store's lifetime: stages may keep a `Field<T>&`, but must
// re-read `data()` after a resize.
#pragma once

#include "fluid/types.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <typeinfo>
#include <vector>

namespace swirl {

// The value a new particle's field starts with unless the caller gives one: zero, never uninitialised
// memory (Eigen's default constructor leaves its coefficients undefined).
template <class T>
T fieldZero() {
    if constexpr (std::is_arithmetic<T>::value)
        return T(0);
    else
        return T::Zero();
}

class FieldBase {
public:
    FieldBase(std::string name, bool persistent) : name_(std::move(name)), persistent_(persistent) {}
    virtual ~FieldBase() = default;
    const std::string& name() const { return name_; }
    bool persistent() const { return persistent_; }
    virtual const std::type_info& type() const = 0;
    virtual void resize(std::size_t n) = 0;
    virtual void reserve(std::size_t n) = 0;
    virtual std::size_t elementBytes() const = 0;
    virtual std::size_t capacityBytes() const = 0;
    // Gathers data[order[k]] into position k, using `scratch` (at least n · elementBytes()).
    virtual void permute(const Index* order, std::size_t n, unsigned char* scratch) = 0;
    // The values as bytes (size() · elementBytes()), for checkpoints: copied out and back verbatim.
    virtual const void* rawData() const = 0;
    virtual void* rawData() = 0;

private:
    std::string name_;
    bool persistent_;
};

template <class T>
class Field final : public FieldBase {
    static_assert(std::is_trivially_destructible<T>::value, "particle fields hold plain values (permute copies bytes)");

public:
    Field(std::string name, bool persistent, T init) : FieldBase(std::move(name), persistent), init_(init) {}

    T* data() { return values_.data(); }
    const T* data() const { return values_.data(); }
    T& operator[](std::size_t i) { return values_[i]; }
    const T& operator[](std::size_t i) const { return values_[i]; }
    std::size_t size() const { return values_.size(); }
    std::vector<T>& values() { return values_; }
    const std::vector<T>& values() const { return values_; }

    const std::type_info& type() const override { return typeid(T); }
    void resize(std::size_t n) override { values_.resize(n, init_); }
    void reserve(std::size_t n) override { values_.reserve(n); }
    std::size_t elementBytes() const override { return sizeof(T); }
    std::size_t capacityBytes() const override { return values_.capacity() * sizeof(T); }
    void permute(const Index* order, std::size_t n, unsigned char* scratch) override;
    const void* rawData() const override { return values_.data(); }
    void* rawData() override { return values_.data(); }

private:
    std::vector<T> values_;
    T init_;
};

class ParticleStore {
public:
    std::size_t size() const { return size_; }
    // Particles the fields hold room for without reallocating (the largest reserve, or the size).
    std::size_t capacity() const { return std::max(size_, reserved_); }
    // New particles take each field's initial value. Within the reserved capacity, no field reallocates.
    void resize(std::size_t n);
    void reserve(std::size_t n);
    // Removes the particles with remove[i] != 0, keeping the order of the others; `order` is reused scratch.
    void removeFlagged(const std::uint8_t* remove, std::vector<Index>& order);

    // Registers a field that travels with its particle (re-ordered by permute). Adding an existing field
    // of the same type returns it; a different type is a programming error.
    template <class T>
    Field<T>& add(const std::string& name, T init = fieldZero<T>()) {
        return addImpl<T>(name, true, init);
    }
    // Registers a per-particle scratch buffer: sized with the store, never permuted.
    template <class T>
    Field<T>& addScratch(const std::string& name, T init = fieldZero<T>()) {
        return addImpl<T>(name, false, init);
    }

    bool has(const std::string& name) const { return fields_.count(name) != 0; }
    // Any field by name, untyped (checkpoints); null if not registered.
    FieldBase* find(const std::string& name) {
        auto it = fields_.find(name);
        return it == fields_.end() ? nullptr : it->second.get();
    }
    const FieldBase* find(const std::string& name) const { return const_cast<ParticleStore*>(this)->find(name); }

    template <class T>
    Field<T>& get(const std::string& name) {
        auto it = fields_.find(name);
        if (it == fields_.end()) throw std::logic_error("particle field '" + name + "' is not registered");
        if (it->second->type() != typeid(T))
            throw std::logic_error("particle field '" + name + "' has another type");
        return static_cast<Field<T>&>(*it->second);
    }
    template <class T>
    const Field<T>& get(const std::string& name) const {
        return const_cast<ParticleStore*>(this)->get<T>(name);
    }

    // Re-orders every persistent field so that new particle k is old particle order[k].
    void permute(const std::vector<Index>& order);

    std::vector<std::string> fieldNames() const;
    // Bytes held by all fields (capacity, scratch included).
    std::size_t memoryBytes() const;

private:
    template <class T>
    Field<T>& addImpl(const std::string& name, bool persistent, T init) {
        auto it = fields_.find(name);
        if (it != fields_.end()) {
            if (it->second->type() != typeid(T))
                throw std::logic_error("particle field '" + name + "' registered twice with different types");
            return static_cast<Field<T>&>(*it->second);
        }
        auto field = std::make_unique<Field<T>>(name, persistent, init);
        field->resize(size_);
        Field<T>& ref = *field;
        fields_.emplace(name, std::move(field));
        return ref;
    }

    std::size_t size_ = 0;
    std::size_t reserved_ = 0;
    std::map<std::string, std::unique_ptr<FieldBase>> fields_;
    std::vector<unsigned char> permuteScratch_;
};

template <class T>
void Field<T>::permute(const Index* order, std::size_t n, unsigned char* scratch) {
    T* tmp = reinterpret_cast<T*>(scratch);
    T* v = values_.data();
    for (std::size_t k = 0; k < n; ++k) std::memcpy(static_cast<void*>(tmp + k), static_cast<const void*>(v + order[k]), sizeof(T));
    std::memcpy(static_cast<void*>(v), static_cast<const void*>(tmp), n * sizeof(T));
}

}  // namespace swirl
