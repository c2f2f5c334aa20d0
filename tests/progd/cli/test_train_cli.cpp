// progd train end to end: a run killed with SIGKILL mid-training and resumed ends with the same weights as an
// uninterrupted run; a run folder is never overwritten by another run.
#include <doctest/doctest.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "dyngraph/io/safetensors.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

int progd(const std::vector<std::string>& args, const fs::path& log) {
  std::string cmd = std::string("\"") + dyngraph::testing::progd_executable() + "\"";
  for (const auto& a : args) cmd += " \"" + a + "\"";
  cmd += " > \"" + log.string() + "\" 2>&1";
  return std::system(cmd.c_str());
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A small model with INTERACTION's horizon (the generated data's 10 + 30 steps), cheap enough for a test.
constexpr const char* kConfig = R"({"preset": "small", "hidden": 16, "modes": 2,
  "agent_encoder": {"layers": 1, "heads": 2, "feedforward": 32}, "road_gcn": {"heads": 2, "feedforward": 32},
  "fusion": {"layers": 1}, "decoder": {"heads": 2, "feedforward": 32}})";

std::vector<std::string> train_args(const fs::path& data, const fs::path& config, const fs::path& out,
                                    const fs::path& cache) {
  return {"train", "--data", data.string(), "--config", config.string(), "--out", out.string(), "--threads", "2",
          "--max-steps", "24", "--epochs", "0", "--batch", "2", "--checkpoint-every", "2", "--cache", cache.string()};
}

// The model's tensors of a checkpoint (the optimizer's too), by name.
std::map<std::string, std::vector<std::byte>> tensors(const fs::path& file) {
  std::map<std::string, std::vector<std::byte>> out;
  for (const auto& [name, t] : dyngraph::io::load_safetensors(file).tensors) out[name].assign(t.bytes().begin(), t.bytes().end());
  return out;
}

}  // namespace

TEST_CASE("progd train: kill -9 mid-run, then --resume, ends with the weights of an uninterrupted run") {
  dyngraph::testing::ScratchDir dir("progd-train-cli");
  const fs::path data = dir.path() / "data", config = dir.path() / "tiny.json", cache = dir.path() / "cache";
  REQUIRE(progd({"generate", "--out", data.string(), "--cases", "20", "--seed", "4"}, dir.path() / "gen.log") == 0);
  std::ofstream(config) << kConfig;

  const fs::path straight = dir.path() / "straight";
  REQUIRE_MESSAGE(progd(train_args(data / "train", config, straight, cache), dir.path() / "straight.log") == 0,
                  read(dir.path() / "straight.log"));
  CHECK(read(dir.path() / "straight.log").find("trained 24 steps") != std::string::npos);

  // The same run in a child process, killed with SIGKILL once it has saved a checkpoint past step 4.
  const fs::path killed = dir.path() / "killed";
  std::fflush(nullptr);  // the child must not repeat what this process has buffered
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    const auto args = train_args(data / "train", config, killed, cache);
    std::vector<char*> argv{const_cast<char*>(dyngraph::testing::progd_executable())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const std::string log = (dir.path() / "killed.log").string();
    std::freopen(log.c_str(), "w", stderr);
    std::freopen(log.c_str(), "a", stdout);
    execv(dyngraph::testing::progd_executable(), argv.data());
    _exit(127);
  }
  bool saved = false;
  for (int i = 0; i < 6000 && !saved; ++i) {  // up to 10 minutes on a loaded machine
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::string log = read(killed / "log.jsonl");
    saved = fs::exists(killed / "last.safetensors") && log.find("\"step\":5,") != std::string::npos;
    int status = 0;
    if (waitpid(child, &status, WNOHANG) == child) FAIL("the training child ended before it was killed");
  }
  REQUIRE(saved);
  REQUIRE(kill(child, SIGKILL) == 0);
  int status = 0;
  waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  const std::string interrupted = read(killed / "log.jsonl");
  CHECK(interrupted.find("\"step\":24,") == std::string::npos);

  REQUIRE_MESSAGE(progd({"train", "--resume", killed.string()}, dir.path() / "resumed.log") == 0,
                  read(dir.path() / "resumed.log"));
  CHECK(read(dir.path() / "resumed.log").find("resuming") != std::string::npos);
  const auto a = tensors(straight / "last.safetensors"), b = tensors(killed / "last.safetensors");
  CHECK(a.size() == b.size());
  for (const auto& [name, bytes] : a) {
    CAPTURE(name);
    REQUIRE(b.count(name) == 1);
    CHECK(bytes == b.at(name));
  }

  // Another run into an existing run folder is refused; the folder is untouched.
  const std::string before = read(straight / "log.jsonl");
  CHECK(progd(train_args(data / "train", config, straight, cache), dir.path() / "again.log") != 0);
  CHECK(read(dir.path() / "again.log").find("already holds a training run") != std::string::npos);
  CHECK(read(straight / "log.jsonl") == before);
}
