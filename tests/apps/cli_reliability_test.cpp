// Reliability through the real binary (docs/reliability.md): no output may destroy an input or a
// non-regular file, multi-file outputs are all-or-nothing, flags are range-checked before any
// work starts (exit 2), a search without a member fails, and messages name the file.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"

namespace srmpc {
namespace {

namespace fs = std::filesystem;
using test::RunSrmpc;

// No message may end in the errno text of a call that did not fail.
void ExpectNoSuccessText(const test::CommandResult& r) {
  EXPECT_EQ(r.err.find("Success"), std::string::npos) << r.err;
}

// y = x0 * x1 + 1 on a grid.
void WriteTrainCsv(const fs::path& p, int rows = 60) {
  std::ofstream out(p);
  out << "x0,x1,y\n";
  for (int i = 0; i < rows; ++i) {
    const double a = std::sin(0.7 * i) * 2, b = std::cos(0.3 * i) * 1.5;
    out << a << "," << b << "," << a * b + 1 << "\n";
  }
}

// A measured-series CSV for narx --from-csv: inputs f_Hz, zc, outputs H_m, qc_m3h.
void WriteSeriesCsv(const fs::path& p, int rows = 400) {
  std::ofstream out(p);
  out << "f_Hz,zc,H_m,qc_m3h\n";
  for (int i = 0; i < rows; ++i) {
    const double f = 40 + 5 * std::sin(0.05 * i), z = 0.3 + 0.1 * std::cos(0.031 * i);
    out << f << "," << z << "," << 60 + 0.8 * f - 20 * z + std::sin(0.2 * i) << ","
        << 1 + 0.01 * f + z * 0.5 + 0.01 * std::cos(0.3 * i) << "\n";
  }
}

void WriteSimInputs(const fs::path& p) {
  WriteFileAtomically(p, "t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n");
}

// A one-member front, through front import (no search).
fs::path MakeFront(const test::TempDir& dir) {
  WriteTrainCsv(dir / "train.csv");
  const fs::path front = dir / "front.json";
  const auto r = RunSrmpc({"front", "import", "--equation", "x0 * x1 + 1", "--train",
                           (dir / "train.csv").string(), "--target", "y", "--out", front.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return front;
}

// --- 1. outputs never destroy ------------------------------------------------------------

TEST(CliReliability, OutputsRefuseSymlinksDirectoriesFifosAndDevices) {
  test::TempDir dir;
  WriteSimInputs(dir / "in.csv");
  const auto simulate = [&](const fs::path& out) {
    return RunSrmpc({"simulate", "--inputs", (dir / "in.csv").string(), "--out", out.string()});
  };
  // a symlink to a file: neither the link nor the file it points to is touched
  WriteFileAtomically(dir / "precious.csv", "keep me\n");
  fs::create_symlink(dir / "precious.csv", dir / "link.csv");
  auto r = simulate(dir / "link.csv");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("link.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("symbolic link"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir / "link.csv"));
  EXPECT_EQ(test::ReadFile(dir / "precious.csv"), "keep me\n");
  // a directory where a file is expected
  fs::create_directory(dir / "adir");
  r = simulate(dir / "adir");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("adir"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("directory"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_directory(dir / "adir"));
  // a FIFO
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  r = simulate(dir / "fifo");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("FIFO"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_fifo(dir / "fifo"));
  // a device node
  r = simulate("/dev/null");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/dev/null"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("device"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  // the input itself
  r = simulate(dir / "in.csv");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--inputs"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(dir / "in.csv"), "t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n");
  // no temporary left anywhere
  EXPECT_EQ(test::ListDir(dir.path()),
            (std::vector<std::string>{"adir", "fifo", "in.csv", "link.csv", "precious.csv"}));
}

TEST(CliReliability, FitNeverWritesOverItsInputs) {
  test::TempDir dir;
  WriteTrainCsv(dir / "train.csv");
  const std::string train = (dir / "train.csv").string();
  const std::string before = test::ReadFile(train);
  // --out, --csv, --checkpoint equal to --train, and --out spelled differently (./x/../x)
  const std::string alias = (dir / "." / "train.csv").string();
  for (const auto& extra : std::vector<std::vector<std::string>>{
           {"--out", train},
           {"--out", alias},
           {"--out", (dir / "f.json").string(), "--csv", train},
           {"--out", (dir / "f.json").string(), "--checkpoint", train}}) {
    std::vector<std::string> args = {"fit", "--train", train,           "--target",
                                     "y",   "--quiet", "--niterations", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = RunSrmpc(args);
    EXPECT_EQ(r.exit_code, 1) << extra[1];
    EXPECT_NE(r.err.find("--train"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("train.csv"), std::string::npos) << r.err;
    EXPECT_EQ(test::ReadFile(train), before);
    EXPECT_EQ(test::ListDir(dir.path()), std::vector<std::string>{"train.csv"});
  }
  // two outputs on one file
  const auto r = RunSrmpc({"fit", "--train", train, "--target", "y", "--out",
                           (dir / "f.json").string(), "--csv", (dir / "f.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("name the same path"), std::string::npos) << r.err;
}

TEST(CliReliability, FrontExportSelectImportNeverWriteOverTheirInput) {
  test::TempDir dir;
  const fs::path front = MakeFront(dir);
  const std::string before = test::ReadFile(front);
  ASSERT_FALSE(before.empty());
  auto r =
      RunSrmpc({"front", "export", front.string(), "--format", "infix", "--out", front.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--front"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "select", front.string(), "--index", "0", "--out", front.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(test::ReadFile(front), before);
  const std::string train = (dir / "train.csv").string();
  const std::string train_before = test::ReadFile(train);
  r = RunSrmpc(
      {"front", "import", "--equation", "x0", "--train", train, "--target", "y", "--out", train});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--train"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(train), train_before);
  EXPECT_EQ(test::ListDir(dir.path()), (std::vector<std::string>{"front.json", "train.csv"}));
}

TEST(CliReliability, ReportNeverWritesOverARunFile) {
  test::TempDir dir;
  fs::create_directories(dir / "runs" / "a");
  WriteFileAtomically(dir / "runs" / "a" / "summary.json", "{\"x\": 1}\n");
  const auto r = RunSrmpc({"report", "--runs", (dir / "runs").string(), "--no-plots", "--out",
                           (dir / "runs" / "a" / "summary.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("summary.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--runs"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(dir / "runs" / "a" / "summary.json"), "{\"x\": 1}\n");
}

TEST(CliReliability, NarxNeverDeletesItsOwnInput) {
  test::TempDir dir;
  // --from-csv DIR/H/in.csv --out DIR: the H data set would replace the folder of its input
  fs::create_directories(dir / "H");
  WriteSeriesCsv(dir / "H" / "in.csv");
  const std::string before = test::ReadFile(dir / "H" / "in.csv");
  auto r = RunSrmpc(
      {"narx", "--from-csv", (dir / "H" / "in.csv").string(), "--out", dir.path().string()});
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("in.csv"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(dir / "H" / "in.csv"), before);
  EXPECT_EQ(test::ListDir(dir.path()), std::vector<std::string>{"H"});
  EXPECT_EQ(test::ListDir(dir / "H"), std::vector<std::string>{"in.csv"});
  // --out the CSV itself
  r = RunSrmpc({"narx", "--from-csv", (dir / "H" / "in.csv").string(), "--out",
                (dir / "H" / "in.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(test::ReadFile(dir / "H" / "in.csv"), before);

  // --campaign-dir C --out C: the campaign's data-set folder would replace C/zone1
  const fs::path c = dir / "c";
  ASSERT_EQ(RunSrmpc({"datagen", "--campaign", "zone1", "--samples", "300", "--out", c.string(),
                      "--quiet"})
                .exit_code,
            0);
  const std::string csv = test::ReadFile(c / "zone1" / "campaign.csv");
  ASSERT_FALSE(csv.empty());
  r = RunSrmpc({"narx", "--campaign-dir", c.string(), "--out", c.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--campaign-dir"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(c / "zone1" / "campaign.csv"), csv);
  EXPECT_TRUE(fs::exists(c / "zone1" / "campaign.json"));
  EXPECT_EQ(test::ListDir(c), std::vector<std::string>{"zone1"});
}

TEST(CliReliability, DataSetFilesAreInputs) {
  test::TempDir dir;
  WriteSeriesCsv(dir / "in.csv");
  ASSERT_EQ(
      RunSrmpc({"narx", "--from-csv", (dir / "in.csv").string(), "--out", (dir / "ds").string()})
          .exit_code,
      0);
  const fs::path ds = dir / "ds" / "H";
  const std::string train = test::ReadFile(ds / "train.csv");
  ASSERT_FALSE(train.empty());
  auto r = RunSrmpc(
      {"fit", "--dataset", ds.string(), "--target", "H_t0", "--out", (ds / "train.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--dataset"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "import", "--equation", "H_t1", "--dataset", ds.string(), "--target",
                "H_t0", "--out", (ds / "dataset.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--dataset"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(ds / "train.csv"), train);
  // a new file beside the data set is fine
  r = RunSrmpc({"front", "import", "--equation", "H_t1", "--dataset", ds.string(), "--target",
                "H_t0", "--out", (ds / "front.json").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ListDir(ds), (std::vector<std::string>{"dataset.json", "front.json", "test.csv",
                                                         "train.csv", "validation.csv"}));
}

// --- 2. all-or-nothing multi-file outputs -------------------------------------------------

TEST(CliReliability, ScenarioWritesAllRunFilesOrNone) {
  test::TempDir dir;
  WriteFileAtomically(dir / "short.json",
                      R"({"samples": 6, "setpoints": [{"k": 0, "H_m": 38.0, "qc_m3h": 1.2}]})");
  fs::create_directories(dir / "run" / "summary.json");  // summary.json cannot be written
  const auto r = RunSrmpc({"scenario", "--id", "1", "--controller", "NMPC_MM", "--config",
                           (dir / "short.json").string(), "--out", (dir / "run").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("summary.json"), std::string::npos) << r.err;
  EXPECT_EQ(test::ListDir(dir / "run"), std::vector<std::string>{"summary.json"});
  // the config as the output folder's scenario.json: refused before the run
  fs::create_directory(dir / "run2");
  WriteFileAtomically(dir / "run2" / "scenario.json", test::ReadFile(dir / "short.json"));
  const auto r2 =
      RunSrmpc({"scenario", "--id", "1", "--controller", "NMPC_MM", "--config",
                (dir / "run2" / "scenario.json").string(), "--out", (dir / "run2").string()});
  EXPECT_EQ(r2.exit_code, 1);
  EXPECT_NE(r2.err.find("--config"), std::string::npos) << r2.err;
  EXPECT_EQ(test::ListDir(dir / "run2"), std::vector<std::string>{"scenario.json"});
}

TEST(CliReliability, FitWritesFrontAndCsvOrNeither) {
  test::TempDir dir;
  WriteTrainCsv(dir / "train.csv");
  fs::create_directory(dir / "table.csv");  // --csv cannot be written
  auto r = RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--target", "y", "--quiet",
                     "--niterations", "1", "--no-checkpoint", "--out",
                     (dir / "front.json").string(), "--csv", (dir / "table.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("table.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "front.json"));
  r = RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--target", "y", "--quiet",
                "--niterations", "1", "--no-checkpoint", "--out", (dir / "front.json").string(),
                "--csv", (dir / "missing" / "table.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  EXPECT_EQ(test::ListDir(dir.path()), (std::vector<std::string>{"table.csv", "train.csv"}));
}

// --- 3. flag ranges before work starts ---------------------------------------------------

TEST(CliReliability, FlagRangesAreFlagErrors) {
  test::TempDir dir;
  WriteTrainCsv(dir / "train.csv");
  const std::string train = (dir / "train.csv").string(), out = (dir / "o").string();
  const std::vector<std::string> fit = {"fit", "--train", train,        "--target",
                                        "y",   "--out",   out + ".json"};
  const auto with = [](std::vector<std::string> base, const std::vector<std::string>& extra) {
    base.insert(base.end(), extra.begin(), extra.end());
    return base;
  };
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{"datagen", "--campaign", "zone1", "--threads", "70000", "--out", out}, "--threads"},
      {{"narx", "--from-csv", train, "--threads", "70000", "--out", out}, "--threads"},
      {with(fit, {"--threads", "70000"}), "--threads"},
      {with(fit, {"--threads", "-1"}), "--threads"},
      {{"narx", "--from-csv", train, "--nu", "2147483647", "--out", out}, "--nu"},
      {{"narx", "--from-csv", train, "--ny", "1001", "--out", out}, "--ny"},
      {with(fit, {"--timeout", "inf"}), "--timeout"},
      {with(fit, {"--timeout", "1e-9"}), "--timeout"},
      {with(fit, {"--timeout", "0"}), "--timeout"},
      {with(fit, {"--timeout", "-5"}), "--timeout"},
      {with(fit, {"--timeout", "nan"}), "--timeout"},
      {{"datagen", "--campaign", "zone1", "--noise-sigma-H", "1e308", "--out", out},
       "--noise-sigma-H"},
      {{"datagen", "--campaign", "zone1", "--noise-sigma-qc", "-1", "--out", out},
       "--noise-sigma-qc"},
      // stray positional arguments
      {{"steady", "--f", "50", "--zc", "0.3", "extra"}, "'extra'"},
      {with(fit, {"stray"}), "'stray'"},
      {{"datagen", "--campaign", "zone1", "--out", out, "x"}, "'x'"},
      {{"narx", "--from-csv", train, "--out", out, "y"}, "'y'"},
      {{"front", "show", train, "second.json"}, "'second.json'"},
      {{"report", "--runs", dir.path().string(), "z"}, "'z'"},
  };
  for (const auto& c : cases) {
    const auto r = RunSrmpc(c.args);
    std::string line;
    for (const auto& a : c.args) line += a + " ";
    EXPECT_EQ(r.exit_code, 2) << line << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << line << "\n" << r.err;
  }
  EXPECT_EQ(test::ListDir(dir.path()), std::vector<std::string>{"train.csv"});
}

// --- 4. a search without a member --------------------------------------------------------

TEST(CliReliability, SearchWithoutMemberIsAnError) {
  test::TempDir dir;
  WriteTrainCsv(dir / "train.csv", 4000);
  // A large population with the shortest timeout: members join the hall of fame only at the
  // first synchronisation, and building and evaluating 64 x 3000 members on 4000 rows takes far
  // longer than 0.01 s on any machine, so the timeout fires before one is kept.
  WriteFileAtomically(
      dir / "opts.json",
      R"({"populations": 64, "population_size": 3000, "ncycles_per_iteration": 3000})");
  const auto r =
      RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--target", "y", "--options",
                (dir / "opts.json").string(), "--timeout", "0.01", "--threads", "1", "--quiet",
                "--no-checkpoint", "--out", (dir / "front.json").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no member"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "front.json"));
  EXPECT_FALSE(fs::exists(dir / "front.csv"));
}

// --- 5. messages -------------------------------------------------------------------------

TEST(CliReliability, JsonNumberOverflowNamesTheFile) {
  test::TempDir dir;
  WriteTrainCsv(dir / "train.csv");
  WriteFileAtomically(dir / "opts.json", R"({"populations": 1e400})");
  auto r = RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--target", "y", "--options",
                     (dir / "opts.json").string(), "--out", (dir / "f.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("opts.json"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  WriteFileAtomically(dir / "front.json", R"({"schema": "x", "loss": -1e400})");
  r = RunSrmpc({"front", "show", (dir / "front.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("front.json"), std::string::npos) << r.err;
  ExpectNoSuccessText(r);
}

TEST(CliReliability, ReadErrorsNeverSaySuccess) {
  test::TempDir dir;
  fs::create_directory(dir / "d.csv");
  auto r = RunSrmpc(
      {"simulate", "--inputs", (dir / "d.csv").string(), "--out", (dir / "o.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("is a directory"), std::string::npos) << r.err;
  ExpectNoSuccessText(r);
  r = RunSrmpc({"front", "show", (dir / "nothing.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nothing.json"), std::string::npos) << r.err;
  ExpectNoSuccessText(r);
}

TEST(CliReliability, OutOfMemoryIsAClearError) {
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer reserves terabytes of shadow address space (a 1 GiB limit stops it from
  // starting) and aborts on a huge allocation instead of throwing std::bad_alloc.
  GTEST_SKIP() << "not meaningful under AddressSanitizer";
#endif
  test::TempDir dir;
  // 1e8 samples (the --samples limit) under a 1 GiB address-space limit: the first large
  // allocation fails.
  const std::string cmd =
      "ulimit -v 1048576; '" + test::SrmpcBinary().string() +
      "' datagen --campaign zone1 --samples 100000000 --threads 1 --quiet --out '" +
      (dir / "out").string() + "' >/dev/null 2>'" + (dir / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << status;
  const std::string err = test::ReadFile(dir / "err");
  EXPECT_EQ(WEXITSTATUS(status), 1) << err;
  EXPECT_NE(err.find("out of memory while"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace srmpc
