#include "app/output/file_util.h"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace swirl {

void writeFileAtomically(const std::string& path, const std::string& bytes) {
    const std::string tmp = path + ".tmp";
    // A file-size limit must surface as a write error, not kill the process mid-frame.
    std::signal(SIGXFSZ, SIG_IGN);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error("cannot create " + tmp + ": " + std::strerror(errno));
    const std::size_t written = std::fwrite(bytes.data(), 1, bytes.size(), f);
    int err = written == bytes.size() ? 0 : errno;
    if (std::fflush(f) != 0 && !err) err = errno;
    if (std::fclose(f) != 0 && !err) err = errno;
    if (err || written != bytes.size()) {
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot write " + path + ": " + std::strerror(err ? err : EIO));
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        err = errno;
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(err));
    }
}

void ensureWritableDirectory(const std::string& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error("cannot create output directory " + dir + ": " + ec.message());
    const std::string probe = (std::filesystem::path(dir) / ".swirl_write_test").string();
    std::FILE* f = std::fopen(probe.c_str(), "wb");
    if (!f) throw std::runtime_error("output directory " + dir + " is not writable: " + std::strerror(errno));
    std::fclose(f);
    std::remove(probe.c_str());
}

namespace {
// A "Key:   1234 kB" line of /proc/self/status, in bytes; 0 if absent.
std::size_t procStatusBytes(const char* key) {
    std::ifstream status("/proc/self/status");
    std::string line;
    const std::size_t len = std::strlen(key);
    while (std::getline(status, line))
        if (line.compare(0, len, key) == 0) return std::size_t(std::stoull(line.substr(len))) * 1024;
    return 0;
}
}  // namespace

std::size_t peakMemoryBytes() { return procStatusBytes("VmHWM:"); }
std::size_t residentMemoryBytes() { return procStatusBytes("VmRSS:"); }

std::string frameFileName(const std::string& stem, int frame, const std::string& extension) {
    char buf[32];
    std::snprintf(buf, sizeof buf, ".%04d.", frame);
    return stem + buf + extension;
}

}  // namespace swirl
