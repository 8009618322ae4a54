#include "app/output/file_util.h"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <streambuf>
#include <stdexcept>
#include <string>

namespace swirl {

namespace {

// A stream buffer over a C file that keeps the first error's errno (the stream itself only sets badbit).
class FileSink : public std::streambuf {
public:
    explicit FileSink(std::FILE* f) : f_(f) {}
    int error() const { return err_; }

protected:
    std::streamsize xsputn(const char* s, std::streamsize n) override {
        const std::size_t written = std::fwrite(s, 1, std::size_t(n), f_);
        if (written != std::size_t(n) && !err_) err_ = errno ? errno : EIO;
        return std::streamsize(written);
    }
    int_type overflow(int_type c) override {
        if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
        const char ch = traits_type::to_char_type(c);
        return xsputn(&ch, 1) == 1 ? c : traits_type::eof();
    }

private:
    std::FILE* f_;
    int err_ = 0;
};

// Opens path + ".tmp", lets `write` fill it, closes it and renames it to `path`; removes the temporary on any
// failure (write(f) returns the errno of a failed write, 0 if none).
void writeThroughTemporary(const std::string& path, const std::function<int(std::FILE*)>& write) {
    const std::string tmp = path + ".tmp";
    // A file-size limit must surface as a write error, not kill the process mid-frame.
    std::signal(SIGXFSZ, SIG_IGN);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error("cannot create " + tmp + ": " + std::strerror(errno));
    int err = 0;
    try {
        err = write(f);
    } catch (...) {
        std::fclose(f);
        std::remove(tmp.c_str());
        throw;
    }
    if (std::fflush(f) != 0 && !err) err = errno ? errno : EIO;
    if (std::fclose(f) != 0 && !err) err = errno ? errno : EIO;
    if (err) {
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot write " + path + ": " + std::strerror(err));
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        err = errno;
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(err));
    }
}

}  // namespace

void writeFileAtomically(const std::string& path, const std::string& bytes) {
    writeThroughTemporary(path, [&](std::FILE* f) {
        errno = 0;
        return std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() ? 0 : (errno ? errno : EIO);
    });
}

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
    writeThroughTemporary(path, [&](std::FILE* f) {
        std::setvbuf(f, nullptr, _IOFBF, std::size_t(1) << 20);  // a few large writes, not one per 4 KB
        FileSink sink(f);
        std::ostream os(&sink);
        write(os);
        os.flush();
        return sink.error() ? sink.error() : (os ? 0 : EIO);
    });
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
