#pragma once
// Child processes for the tests that run a real program (posegraphd): start one with its output
// in a file, and wait for it to exit with an explicit policy for when it does not.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace posegraph::test {

// Runs words[0] (a path) with the arguments words[1..], stdout and stderr to `output`
// (truncated), and `env` (name, value) set in its environment. Everything is built before
// fork(): the child only opens, redirects and execs (exit 127 if that fails), as a child of a
// process with threads must.
inline pid_t spawn(const std::vector<std::string>& words, const std::filesystem::path& output,
                   const std::vector<std::pair<std::string, std::string>>& env = {}) {
  std::vector<std::string> w = words, e;
  for (char** v = environ; *v; ++v) {
    const std::string var = *v;
    bool replaced = false;
    for (const auto& kv : env) replaced = replaced || var.rfind(kv.first + "=", 0) == 0;
    if (!replaced) e.push_back(var);
  }
  for (const auto& [name, value] : env) e.push_back(name + "=" + value);
  std::vector<char*> argv, envp;
  for (auto& s : w) argv.push_back(s.data());
  for (auto& s : e) envp.push_back(s.data());
  argv.push_back(nullptr);
  envp.push_back(nullptr);
  const std::string out = output.string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

// What wait_exit() does with a process still running when the time is up.
enum class OnTimeout {
  LeaveRunning,  // the caller still has it (to signal it, or to check it is still running)
  Kill,          // SIGKILL and reap it: no process outlives the test
};

// Waits up to `ms` for `pid` to exit. Returns its exit status (128 + the signal if a signal
// ended it), or -1 when it is still running at the deadline (then handled as `on_timeout` says).
inline int wait_exit(pid_t pid, int ms, OnTimeout on_timeout) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  int st = 0;
  for (;;) {
    if (waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    if (std::chrono::steady_clock::now() >= end) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (on_timeout == OnTimeout::Kill) {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
  }
  return -1;
}

}  // namespace posegraph::test
