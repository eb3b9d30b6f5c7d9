// End-to-end tests of the `galvaplan` command: exit statuses, messages, and no partial output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Result {
  int status = -1;
  std::string output;  // stdout and stderr together
};

Result RunCli(const std::string& args) {
  const std::string command = std::string(GALVAPLAN_CLI_PATH) + " " + args + " 2>&1";
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe))
    r.output += buffer.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("galvaplan_cli_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Out(const char* name) const { return (dir_ / name).string(); }
  bool DirectoryIsEmpty() const { return fs::is_empty(dir_); }
  fs::path dir_;
};

TEST_F(CliTest, ProfileWritesTheDocumentedColumns) {
  const Result r = RunCli("profile --field-V-per-cm 5 --out " + Out("p.csv"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(Out("p.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "phi_deg,torque_Nm,propulsion_N,potential_J");
  int rows = 0;
  std::string line, first, last;
  while (std::getline(in, line)) {
    if (rows == 0) first = line;
    last = line;
    ++rows;
  }
  EXPECT_EQ(rows, 361);  // −180° … 180° in 1° steps
  EXPECT_EQ(first.substr(0, 5), "-180,");
  EXPECT_EQ(last.substr(0, 4), "180,");
}

TEST_F(CliTest, HelpExitsZero) {
  EXPECT_EQ(RunCli("--help").status, 0);
  const Result r = RunCli("profile --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("--field-V-per-cm"), std::string::npos);
}

struct BadFlags {
  const char* name;
  const char* args;              // {out} is replaced by an output path
  const char* expected_message;  // must appear in the output
};

class CliBadFlags : public CliTest, public ::testing::WithParamInterface<BadFlags> {};

TEST_P(CliBadFlags, ExitTwoNameTheProblemAndWriteNothing) {
  std::string args = GetParam().args;
  const std::string out = Out("p.csv");
  if (const auto pos = args.find("{out}"); pos != std::string::npos) args.replace(pos, 5, out);
  const Result r = RunCli(args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(GetParam().expected_message), std::string::npos) << r.output;
  EXPECT_TRUE(DirectoryIsEmpty()) << "partial output left behind";
}

INSTANTIATE_TEST_SUITE_P(
    Profile, CliBadFlags,
    ::testing::Values(
        BadFlags{"NoSubcommand", "", "subcommand"},
        BadFlags{"UnknownSubcommand", "frobnicate", "frobnicate"},
        BadFlags{"UnknownFlag", "profile --field-V-per-cm 5 --out {out} --field 3", "--field"},
        BadFlags{"MissingField", "profile --out {out}", "--field-V-per-cm"},
        BadFlags{"MissingOut", "profile --field-V-per-cm 5", "--out"},
        BadFlags{"NotANumber", "profile --field-V-per-cm five --out {out}", "five"},
        BadFlags{"NaN", "profile --field-V-per-cm nan --out {out}", "finite"},
        BadFlags{"Infinite", "profile --field-V-per-cm inf --out {out}", "finite"},
        BadFlags{"Negative", "profile --field-V-per-cm -1 --out {out}", ">= 0"},
        BadFlags{"Lethal", "profile --field-V-per-cm 7 --out {out}", "--allow-lethal-field"},
        BadFlags{"Huge", "profile --field-V-per-cm 1e300 --allow-lethal-field --out {out}",
                 "absurd"},
        BadFlags{"StepNotDividing", "profile --field-V-per-cm 5 --step-deg 7 --out {out}",
                 "--step-deg"},
        BadFlags{"BadShape", "profile --field-V-per-cm 5 --boundary-offset-um 20 --out {out}",
                 "--boundary-offset-um"},
        BadFlags{"WidthAboveLength", "profile --field-V-per-cm 5 --width-um 200 --out {out}",
                 "--width-um"},
        BadFlags{"MissingDirectory", "profile --field-V-per-cm 5 --out {out}/missing/p.csv",
                 "cannot write"}),
    [](const ::testing::TestParamInfo<BadFlags>& param_info) {
      return std::string(param_info.param.name);
    });

}  // namespace
