// Nothing lost: outputs on a full disk, a second writer, a killed writer, an
// interrupted run (io/h5_writer.h, io/output_guard.h, io/sweep_engine.h).
//
// The full-disk cases mount a small tmpfs (skipped, with a message, where
// mounting is not allowed), fill it with a file and then free exactly F bytes,
// for every F from 0 past the output's size in steps of a page: whatever F,
// the command either succeeds with the same bytes as on a roomy disk, or
// exits 1 naming "No space left on device" with the previous output as it
// was, no temporary or lock file, and (sweep) every finished run still in its
// journal, so that the same command completes the table once space is freed.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_sandbox.h"
#include "safeqp/io/h5_reader.h"

namespace {

using Catch::Matchers::Contains;

constexpr std::uintmax_t kPage = 4096;

/// A tmpfs of `bytes` mounted at `dir` for the object's lifetime.
class Tmpfs {
 public:
  Tmpfs(const fs::path& dir, std::uintmax_t bytes) : dir_(dir) {
    fs::create_directories(dir);
    const std::string cmd = "mount -t tmpfs -o size=" + std::to_string(bytes) + " tmpfs " +
                            Quote(dir.string()) + " 2>/dev/null";
    mounted_ = std::system(cmd.c_str()) == 0;
  }
  ~Tmpfs() {
    if (mounted_) std::system(("umount " + Quote(dir_.string())).c_str());
  }
  bool mounted() const { return mounted_; }

  /// Fills the file system with `filler`, then frees exactly `free_bytes`.
  void LeaveFree(std::uintmax_t free_bytes) const {
    const fs::path filler = dir_ / "filler";
    {
      std::ofstream f(filler, std::ios::binary | std::ios::app);
      const std::string block(kPage, '\0');
      while (f.write(block.data(), block.size())) {
      }
    }
    const std::uintmax_t size = fs::file_size(filler);
    fs::resize_file(filler, size > free_bytes ? size - free_bytes : 0);
  }

 private:
  fs::path dir_;
  bool mounted_ = false;
};

/// Files of `dir` other than `keep`.
std::set<std::string> Others(const fs::path& dir, const std::set<std::string>& keep) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (!keep.count(n)) out.insert(n);
  }
  return out;
}

std::string CopyScene(const Sandbox& box) {
  fs::copy(SourcePath("tests/fixtures/cli/scene.yaml"), box.work() / "scene.yaml");
  fs::copy(SourcePath("tests/fixtures/cli/sweep.yaml"), box.work() / "sweep.yaml");
  return (box.work() / "scene.yaml").string();
}

bool Skipped(const Tmpfs& disk) {
  if (disk.mounted()) return false;
  WARN("skipped: cannot mount a tmpfs here (needs root or CAP_SYS_ADMIN)");
  return true;
}

// Runs `args` (output `out` inside `disk_dir`) at every free size from 0 to
// `upto`; `previous` is the content `out` holds before each attempt ("" none).
void EveryFreeSize(const Sandbox& box, const Tmpfs& disk, const fs::path& disk_dir,
                   const std::vector<std::string>& args, const std::string& out,
                   const std::string& reference, const std::string& previous, std::uintmax_t upto,
                   bool allow_plan_refusal, std::uintmax_t roomy = 0) {
  int failed = 0, succeeded = 0;
  std::vector<std::uintmax_t> sizes;
  for (std::uintmax_t free_bytes = 0; free_bytes <= upto; free_bytes += kPage) {
    sizes.push_back(free_bytes);
  }
  if (roomy > 0) sizes.push_back(roomy);
  for (const std::uintmax_t free_bytes : sizes) {
    INFO("free bytes " << free_bytes);
    for (const auto& e : fs::directory_iterator(disk_dir)) {
      if (e.path().filename() != "filler") fs::remove_all(e.path());
    }
    fs::remove(disk_dir / "filler");
    if (!previous.empty()) std::ofstream(disk_dir / out, std::ios::binary) << previous;
    disk.LeaveFree(free_bytes);
    const Result r = box.Run(args);
    INFO(Show(r));
    const std::set<std::string> keep = {"filler", out};
    if (r.code == 0) {
      ++succeeded;
      CHECK(ReadText(disk_dir / out) == reference);
      CHECK(Others(disk_dir, keep).empty());
    } else if (r.code == 1 || (allow_plan_refusal && r.code == 2)) {
      ++failed;
      if (r.code == 1) CHECK_THAT(r.err, Contains("No space left on device"));
      if (r.code == 2) CHECK_THAT(r.err, Contains("free"));
      CHECK(Others(disk_dir, keep).empty());  // No temporary, no lock file.
      if (previous.empty()) {
        CHECK_FALSE(fs::exists(disk_dir / out));
      } else {
        CHECK(ReadText(disk_dir / out) == previous);
      }
    } else {
      FAIL("unexpected exit " << r.code);
    }
  }
  CHECK(failed > 0);     // The disk was too small somewhere: the test can fail.
  CHECK(succeeded > 0);  // And large enough at the end.
}

}  // namespace

TEST_CASE("map on a full disk: exit 1 with the reason, the previous file kept, no temporary",
          "[cli][full_disk]") {
  Sandbox box;
  const std::string scene = CopyScene(box);
  const Result ref = box.Run({"map", scene, "-o", "ref.h5"});
  REQUIRE(ref.code == 0);
  const std::string reference = ReadText(box.work() / "ref.h5");
  const fs::path dir = box.work() / "disk";
  const Tmpfs disk(dir, 1 << 20);
  if (Skipped(disk)) return;
  EveryFreeSize(box, disk, dir, {"map", scene, "-o", (dir / "out.h5").string()}, "out.h5",
                reference, "previous map\n", reference.size() + 4 * kPage, false);
}

TEST_CASE("run on a full disk: exit 1 (or refused before simulating), the previous trace kept",
          "[cli][full_disk]") {
  Sandbox box;
  const std::string scene = CopyScene(box);
  const Result ref = box.Run({"run", scene, "-o", "ref.h5"});
  REQUIRE(ref.code == 0);
  const std::string reference = ReadText(box.work() / "ref.h5");
  const fs::path dir = box.work() / "disk";
  // `run` refuses before simulating a trace that may not fit (up to one
  // chunk per dataset: 10 MiB here), so only a roomy disk lets it write.
  const Tmpfs disk(dir, 12 << 20);
  if (Skipped(disk)) return;
  EveryFreeSize(box, disk, dir, {"run", scene, "-o", (dir / "out.h5").string()}, "out.h5",
                reference, "previous trace\n", reference.size() + 4 * kPage, true, 11 << 20);
}

TEST_CASE("sweep on a full disk keeps every finished run: the same command completes the table",
          "[cli][full_disk]") {
  Sandbox box;
  CopyScene(box);
  const std::string sweep = (box.work() / "sweep.yaml").string();
  const Result ref = box.Run({"sweep", sweep, "-o", "ref.h5", "-q"});
  REQUIRE(ref.code == 0);
  const std::string reference = ReadText(box.work() / "ref.h5");
  const fs::path dir = box.work() / "disk";
  const Tmpfs disk(dir, 1 << 20);
  if (Skipped(disk)) return;
  const std::string out = (dir / "t.h5").string();
  int failed = 0;
  for (std::uintmax_t free_bytes = 0; free_bytes <= reference.size() + 8 * kPage;
       free_bytes += kPage) {
    INFO("free bytes " << free_bytes);
    for (const auto& e : fs::directory_iterator(dir)) fs::remove_all(e.path());
    disk.LeaveFree(free_bytes);
    const Result r = box.Run({"sweep", sweep, "-o", out, "-q"});
    INFO(Show(r));
    REQUIRE((r.code == 0 || r.code == 1));
    // Never a temporary or a lock file; a journal only when the table is missing.
    const std::set<std::string> left = Others(dir, {"filler", "t.h5", "t.h5.journal"});
    CHECK(left.empty());
    if (r.code == 0) {
      CHECK(ReadText(out) == reference);
      CHECK_FALSE(fs::exists(out + ".journal"));
      continue;
    }
    ++failed;
    CHECK_THAT(r.err, Contains("No space left on device"));
    CHECK_FALSE(fs::exists(out));
    // Space freed, the same command finishes from what the journal holds.
    fs::remove(dir / "filler");
    const Result again = box.Run({"sweep", sweep, "-o", out, "-q"});
    INFO(Show(again));
    CHECK(again.code == 0);
    CHECK(ReadText(out) == reference);
    CHECK(Others(dir, {"t.h5"}).empty());
  }
  CHECK(failed > 0);
}

TEST_CASE("A second writer of the same output is refused while the first holds the lock", "[cli]") {
  Sandbox box;
  const std::string scene = CopyScene(box);
  const fs::path lock = box.work() / "out.h5.lock";
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX | LOCK_NB) == 0);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"map", scene, "-o", "out.h5"},
        std::vector<std::string>{"run", scene, "-o", "out.h5"},
        std::vector<std::string>{"sweep", "sweep.yaml", "-o", "out.h5"}}) {
    INFO(args[0]);
    const Result r = box.Run(args);
    INFO(Show(r));
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("another safeqp process is writing this output"));
    CHECK_FALSE(fs::exists(box.work() / "out.h5"));
    CHECK_FALSE(fs::exists(box.work() / "out.h5.journal"));
  }
  ::close(fd);  // Released: the next writer goes ahead and removes the lock file after it.
  const Result r = box.Run({"map", scene, "-o", "out.h5"});
  CHECK(r.code == 0);
  CHECK(fs::exists(box.work() / "out.h5"));
  CHECK(box.Files() == std::set<std::string>{"out.h5", "scene.yaml", "sweep.yaml"});
}

TEST_CASE("The temporary file a killed writer left is removed by the next write of that output",
          "[cli]") {
  Sandbox box;
  const std::string scene = CopyScene(box);
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  REQUIRE(child > 0);
  ::waitpid(child, nullptr, 0);  // `child` no longer exists: its temporary is stale.
  const std::string stale = "out.h5.tmp-" + std::to_string(child);
  const std::string live = "out.h5.tmp-" + std::to_string(::getpid());  // This process lives.
  std::ofstream(box.work() / stale) << "stale";
  std::ofstream(box.work() / live) << "live";
  const Result r = box.Run({"map", scene, "-o", "out.h5"});
  CHECK(r.code == 0);
  CHECK_FALSE(fs::exists(box.work() / stale));
  CHECK(fs::exists(box.work() / live));
}

namespace {

/// Starts `safeqp args` in `dir`; returns its pid.
pid_t Start(const fs::path& dir, const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(127);
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 1);
    ::dup2(null, 2);
    std::vector<char*> argv = {const_cast<char*>(SAFEQP_BINARY)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(SAFEQP_BINARY, argv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace

TEST_CASE("SIGINT during run keeps a trace whose runs attribute names only groups it holds",
          "[cli]") {
  Sandbox box;
  const std::string scene = CopyScene(box);
  // Two filters, a long run: the signal arrives during the first.
  const pid_t pid = Start(
      box.work(), {"run", scene, "-o", "out.h5", "--set", "simulation.duration=1000", "--set",
                   "simulation.dt=0.001", "--set", "filters[1]={name: rp2, type: rp, delta: 50}"});
  REQUIRE(pid > 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  // Whenever it arrived: no temporary and no lock file.
  for (const std::string& f : box.Files()) {
    INFO(f);
    CHECK((f == "out.h5" || f == "scene.yaml" || f == "sweep.yaml"));
  }
  if (WIFSIGNALED(status)) {
    CHECK(WTERMSIG(status) == SIGINT);  // Before the handler: nothing written.
    CHECK_FALSE(fs::exists(box.work() / "out.h5"));
    return;
  }
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) <= 1);  // 1 when interrupted (0 had it finished first).
  safeqp::H5Reader h5((box.work() / "out.h5").string());
  REQUIRE(h5.ok());
  std::vector<std::string> runs;
  REQUIRE(h5.ReadAttr("/", "runs", &runs));
  CHECK(!runs.empty());
  for (const std::string& run : runs) {
    INFO(run);
    CHECK(h5.IsGroup("/" + run));
  }
}

TEST_CASE("SIGTERM while map computes removes its temporary and lock files", "[cli]") {
  Sandbox box;
  const std::string scene = CopyScene(box);
  std::ofstream(box.work() / "out.h5") << "previous";
  const pid_t pid = Start(box.work(), {"map", scene, "-o", "out.h5", "--grid", "4001"});
  REQUIRE(pid > 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  CHECK(box.Files() == std::set<std::string>{"out.h5", "scene.yaml", "sweep.yaml"});
  if (WIFSIGNALED(status)) CHECK(ReadText(box.work() / "out.h5") == "previous");
}
