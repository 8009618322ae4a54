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

std::size_t peakMemoryBytes() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::size_t(std::stoull(line.substr(6))) * 1024;
    return 0;
}

std::string frameFileName(const std::string& stem, int frame, const std::string& extension) {
    char buf[32];
    std::snprintf(buf, sizeof buf, ".%04d.", frame);
    return stem + buf + extension;
}

}  // namespace swirl
