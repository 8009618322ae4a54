// `swirl study accuracy --quick` must not break silently: it writes every file, every number in its CSVs
// is finite, every run measures what its scene is for, and the density tolerance does what it says.
#include "test_util.h"

#include "app/analysis/study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <unistd.h>

using namespace swirl;

namespace {

struct Csv {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    int column(const std::string& name) const {
        for (std::size_t i = 0; i < header.size(); ++i)
            if (header[i] == name) return int(i);
        return -1;
    }
};

std::vector<std::string> splitCsvLine(const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    return cells;
}

Csv readCsv(const std::string& path) {
    std::ifstream in(path);
    Csv csv;
    std::string line;
    if (std::getline(in, line)) csv.header = splitCsvLine(line);
    while (std::getline(in, line))
        if (!line.empty()) csv.rows.push_back(splitCsvLine(line));
    return csv;
}

class QuickStudy : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        // One directory per process: ctest runs each test of the suite in its own process, in parallel.
        dir_ = new std::string(
            (std::filesystem::temp_directory_path() / ("swirl_study_test." + std::to_string(getpid()))).string());
        std::filesystem::remove_all(*dir_);
        StudyOptions o;
        o.outDir = *dir_;
        o.sourceDir = test::sourcePath("");
        o.quick = true;
        o.threads = 2;
        o.plot = false;  // the study must not depend on gnuplot; its script and data are checked instead
        exitCode_ = runAccuracyStudy(o);
    }
    static void TearDownTestSuite() {
        std::filesystem::remove_all(*dir_);
        delete dir_;
    }
    static std::string* dir_;
    static int exitCode_;
};
std::string* QuickStudy::dir_ = nullptr;
int QuickStudy::exitCode_ = -1;

const char* kKnobs[] = {"density_tolerance", "divergence_tolerance", "particle_radius", "cfl", "micropolar", "xsph"};

}  // namespace

TEST_F(QuickStudy, WritesEveryFileWithFiniteNumbersAndEachSceneMeasure) {
    ASSERT_EQ(exitCode_, 0);
    for (const char* k : kKnobs) EXPECT_TRUE(std::filesystem::exists(*dir_ + "/" + k + ".csv")) << k;
    EXPECT_TRUE(std::filesystem::exists(*dir_ + "/README.md"));
    EXPECT_TRUE(std::filesystem::exists(*dir_ + "/accuracy.gp"));
    EXPECT_TRUE(std::filesystem::exists(*dir_ + "/plots/dam_break_front_error.csv"));
    EXPECT_TRUE(std::filesystem::exists(*dir_ + "/plots/cavity_re100_error.csv"));
    std::ifstream md(*dir_ + "/README.md");
    const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("load average"), std::string::npos);
    EXPECT_NE(text.find("CPU"), std::string::npos);

    // Every run succeeded, every number is finite, and each scene produced the error it is there for.
    const std::map<std::string, std::string> measureOf = {{"dam_break", "front_error_rms"},
                                                          {"column", "pressure_error_mean"},
                                                          {"cavity_re100", "ghia_u_l2"},
                                                          {"cavity_re1000", "ghia_u_l2"}};
    for (const char* k : kKnobs) {
        const Csv csv = readCsv(*dir_ + "/" + k + ".csv");
        ASSERT_GE(csv.rows.size(), 2u) << k;
        const int status = csv.column("status"), scene = csv.column("scene"), value = csv.column("value");
        ASSERT_GE(status, 0);
        for (const auto& row : csv.rows) {
            ASSERT_EQ(row.size(), csv.header.size()) << k;
            EXPECT_EQ(row[status], "ok") << k << " " << row[scene] << " " << row[value];
            for (std::size_t c = 0; c < row.size(); ++c) {
                if (int(c) == status || int(c) == scene || int(c) == value || row[c].empty()) continue;
                const double x = std::stod(row[c]);
                EXPECT_TRUE(std::isfinite(x)) << k << " " << csv.header[c] << " = " << row[c];
                EXPECT_GE(x, 0) << k << " " << csv.header[c];  // times, counts and error norms
            }
            EXPECT_GT(std::stod(row[csv.column("steps")]), 0) << k;
            EXPECT_GT(std::stod(row[csv.column("wall_s_per_simulated_s")]), 0) << k;
            const std::string& m = measureOf.at(row[scene]);
            EXPECT_FALSE(row[csv.column(m)].empty()) << k << " " << row[scene] << ": no " << m;
            EXPECT_FALSE(row[csv.column("density_error_avg_percent")].empty()) << k;
        }
    }
}

// The achieved mean density error is bounded by the tolerance (unless the solve hit its iteration cap),
// so the run at 1 % cannot end up more accurate than the run at 0.01 %; and the radius sweep's finest run
// differs from itself by zero.
TEST_F(QuickStudy, LooserDensityToleranceGivesLargerDensityErrorAndFinestRadiusIsTheReference) {
    ASSERT_EQ(exitCode_, 0);
    const Csv csv = readCsv(*dir_ + "/density_tolerance.csv");
    const int scene = csv.column("scene"), value = csv.column("value"), err = csv.column("density_error_avg_percent"),
              capped = csv.column("pressure_capped_steps");
    std::map<std::string, std::map<std::string, double>> e;
    for (const auto& row : csv.rows) {
        e[row[scene]][row[value]] = std::stod(row[err]);
        if (row[value] == "0.01") {
            EXPECT_EQ(row[capped], "0") << row[scene];
            EXPECT_LE(std::stod(row[err]), 0.01) << row[scene];
        }
    }
    for (const char* s : {"dam_break", "column"}) {
        ASSERT_TRUE(e[s].count("1") && e[s].count("0.01")) << s;
        EXPECT_GT(e[s]["1"], e[s]["0.01"]) << s;
    }

    // The finest run of the radius sweep is its own reference.
    const Csv radii = readCsv(*dir_ + "/particle_radius.csv");
    const int rs = radii.column("scene"), r = radii.column("particle_radius_m"), diff = radii.column("diff_to_finest");
    std::map<std::string, std::pair<double, std::string>> finest;
    for (const auto& row : radii.rows) {
        const double radius = std::stod(row[r]);
        if (!finest.count(row[rs]) || radius < finest[row[rs]].first) finest[row[rs]] = {radius, row[diff]};
    }
    ASSERT_TRUE(finest.count("dam_break"));
    EXPECT_EQ(finest["dam_break"].second, "0");
    EXPECT_EQ(finest["cavity_re100"].second, "0");
}
