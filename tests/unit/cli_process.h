// Runs the swirl binary as a user would, for the CLI tests: stdout and stderr captured together, the exit
// status, and an optional file-size limit (RLIMIT_FSIZE) that makes every write past it fail like a full disk.
#pragma once

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace swirl::test {

struct ProcessResult {
    int exitCode = -1;  // -1: killed by a signal (signal in `signal`)
    int signal = 0;
    std::string output;  // stdout + stderr
};

// Starts the swirl binary with stdout and stderr going to `logFile`; returns its process id.
inline pid_t startSwirl(const std::vector<std::string>& args, const std::filesystem::path& logFile,
                        long fileSizeLimitBytes = -1) {
    const pid_t pid = fork();
    if (pid == 0) {
        const int fd = ::open(logFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            dup2(fd, 1);
            dup2(fd, 2);
            close(fd);
        }
        if (fileSizeLimitBytes >= 0) {
            const rlimit lim{rlim_t(fileSizeLimitBytes), rlim_t(fileSizeLimitBytes)};
            setrlimit(RLIMIT_FSIZE, &lim);
        }
        std::vector<char*> argv;
        static std::string binary = SWIRL_BINARY;
        argv.push_back(binary.data());
        std::vector<std::string> copy = args;
        for (auto& a : copy) argv.push_back(a.data());
        argv.push_back(nullptr);
        execv(binary.c_str(), argv.data());
        _exit(127);
    }
    return pid;
}

// Waits for a process of startSwirl and collects its exit status and output.
inline ProcessResult waitSwirl(pid_t pid, const std::filesystem::path& logFile) {
    ProcessResult r;
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFEXITED(status)) r.exitCode = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    std::ifstream in(logFile);
    std::stringstream ss;
    ss << in.rdbuf();
    r.output = ss.str();
    return r;
}

inline ProcessResult runSwirl(const std::vector<std::string>& args, const std::filesystem::path& logFile,
                              long fileSizeLimitBytes = -1) {
    return waitSwirl(startSwirl(args, logFile, fileSizeLimitBytes), logFile);
}

// The names in `dir` (not recursive), sorted; empty if it does not exist.
inline std::vector<std::string> listDirectory(const std::filesystem::path& dir) {
    std::vector<std::string> names;
    std::error_code ec;
    for (auto& e : std::filesystem::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

}  // namespace swirl::test
