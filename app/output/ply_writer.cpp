#include "app/output/ply_writer.h"

#include "app/output/file_util.h"
#include "app/output/particle_data.h"

#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <cstdio>
#include <cstring>
#include <functional>
#include <vector>

namespace swirl {

namespace {
struct Column {
    const char* name;
    std::function<float(std::size_t)> value;
};

std::vector<Column> particleColumns(const ParticleStore& f, double rho0) {
    const Vec3* x = f.get<Vec3>("x").data();
    const Vec3* v = f.get<Vec3>("v").data();
    const Real* rho = f.get<Real>("density").data();
    const Real* kappa = f.get<Real>("dfsph.kappa").data();
    std::vector<Column> c = {
        {"x", [=](std::size_t i) { return float(x[i][0]); }},
        {"y", [=](std::size_t i) { return float(x[i][1]); }},
        {"z", [=](std::size_t i) { return float(x[i][2]); }},
        {"vx", [=](std::size_t i) { return float(v[i][0]); }},
        {"vy", [=](std::size_t i) { return float(v[i][1]); }},
        {"vz", [=](std::size_t i) { return float(v[i][2]); }},
        {"density", [=](std::size_t i) { return float(rho[i]); }},
        // p = κ ρ² / ρ0 (dfsph.h), Pa
        {"pressure", [=](std::size_t i) { return float(double(kappa[i]) * rho[i] * rho[i] / rho0); }},
    };
    if (f.has("micropolar.omega")) {
        const Vec3* w = f.get<Vec3>("micropolar.omega").data();
        c.push_back({"wx", [=](std::size_t i) { return float(w[i][0]); }});
        c.push_back({"wy", [=](std::size_t i) { return float(w[i][1]); }});
        c.push_back({"wz", [=](std::size_t i) { return float(w[i][2]); }});
    }
    return c;
}
}  // namespace

std::string encodeParticlesPly(const Simulation& sim) {
    return encodeParticlesPly(sim.fluid(), sim.ownedCount(), sim.restDensity());
}

std::string encodeParticlesPly(const ParticleStore& fluid, std::size_t n, double rho0) {
    const auto columns = particleColumns(fluid, rho0);
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment swirl particles\nelement vertex " +
                         std::to_string(n) + "\n";
    for (auto& c : columns) header += std::string("property float ") + c.name + "\n";
    header += "end_header\n";
    std::string bytes = header;
    const std::size_t stride = columns.size() * sizeof(float);
    bytes.resize(header.size() + n * stride);
    char* out = bytes.data() + header.size();
    forEachParticle(n, [&](std::size_t i) {
        char* p = out + i * stride;
        for (auto& c : columns) {
            const float f = c.value(i);  // x86-64 is little-endian, as the header says
            std::memcpy(p, &f, sizeof f);
            p += sizeof f;
        }
    });
    return bytes;
}

std::string encodeParticleSubsetPly(const Simulation& sim, const std::vector<std::size_t>& indices,
                                   std::size_t offenderCount, const std::string& comment) {
    auto columns = particleColumns(sim.fluid(), sim.restDensity());
    // Floats like the other columns, so every PLY reader (and readParticlesPly) takes the file; particle
    // indices are exact up to 2^24 (16.7 million particles).
    columns.push_back({"index", [&](std::size_t i) { return float(i); }});
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment swirl diagnostic\n";
    for (std::size_t p = 0; p < comment.size();) {
        const std::size_t e = std::min(comment.find('\n', p), comment.size());
        header += "comment " + comment.substr(p, e - p) + "\n";
        p = e + 1;
    }
    header += "element vertex " + std::to_string(indices.size()) + "\n";
    for (auto& c : columns) header += std::string("property float ") + c.name + "\n";
    header += "property float offender\nend_header\n";
    std::string bytes = header;
    const std::size_t stride = (columns.size() + 1) * sizeof(float);
    bytes.resize(header.size() + indices.size() * stride);
    char* out = bytes.data() + header.size();
    for (std::size_t k = 0; k < indices.size(); ++k) {
        char* p = out + k * stride;
        for (auto& c : columns) {
            const float f = c.value(indices[k]);
            std::memcpy(p, &f, sizeof f);
            p += sizeof f;
        }
        const float flag = k < offenderCount ? 1.0f : 0.0f;  // 1: offending particle, 0: a neighbor of one
        std::memcpy(p, &flag, sizeof flag);
    }
    return bytes;
}

std::string writeParticleFrame(const Simulation& sim, const std::string& dir, int frame) {
    return writeParticleFrame(sim.fluid(), sim.ownedCount(), sim.restDensity(), dir, frame);
}

std::string writeParticleFrame(const ParticleStore& fluid, std::size_t count, double rho0, const std::string& dir, int frame) {
    const std::string path = dir + "/" + frameFileName("particles", frame, "ply");
    writeFileAtomically(path, encodeParticlesPly(fluid, count, rho0));
    return path;
}

ParticleData readParticlesPly(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::string line;
    std::getline(in, line);
    if (line != "ply") throw std::runtime_error(path + ": not a PLY file");
    std::size_t count = 0;
    bool binary = false, inVertex = false;
    std::vector<std::string> properties;
    while (std::getline(in, line) && line != "end_header") {
        std::istringstream ss(line);
        std::string word;
        ss >> word;
        if (word == "format") {
            std::string kind;
            ss >> kind;
            binary = kind == "binary_little_endian";
        } else if (word == "element") {
            std::string name;
            ss >> name >> count;
            inVertex = name == "vertex";
        } else if (word == "property" && inVertex) {
            std::string type, name;
            ss >> type >> name;
            if (type != "float") throw std::runtime_error(path + ": property " + name + " is " + type + ", expected float");
            properties.push_back(name);
        }
    }
    if (!binary) throw std::runtime_error(path + ": expected format binary_little_endian");
    std::map<std::string, std::size_t> column;
    for (std::size_t k = 0; k < properties.size(); ++k) column[properties[k]] = k;
    for (const char* need : {"x", "y", "z", "vx", "vy", "vz", "density"})
        if (!column.count(need)) throw std::runtime_error(path + ": the vertex element has no property " + need);
    std::vector<float> row(properties.size());
    ParticleData p;
    p.x.resize(count);
    p.v.resize(count);
    p.density.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
        if (!in.read(reinterpret_cast<char*>(row.data()), std::streamsize(row.size() * sizeof(float))))
            throw std::runtime_error(path + ": file ends after " + std::to_string(i) + " of " + std::to_string(count) +
                                     " particles");
        auto at = [&](const char* name) { return Real(row[column[name]]); };
        p.x[i] = Vec3(at("x"), at("y"), at("z"));
        p.v[i] = Vec3(at("vx"), at("vy"), at("vz"));
        p.density[i] = at("density");
    }
    return p;
}

}  // namespace swirl
