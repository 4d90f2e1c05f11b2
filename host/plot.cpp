// host/plot.cpp -- PNG figures drawn by matplotlib: the figure's data goes to a JSON file beside the
// PNG, and host/plot_figure.py (run with python3, no shell) draws it. See plot.hpp.
#include "plot.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "json.hpp"
#include "output.hpp"

extern char** environ;

#ifndef CAKEFLOW_PLOT_SCRIPT_SOURCE
#define CAKEFLOW_PLOT_SCRIPT_SOURCE ""
#endif

namespace cakeflow::plot {

namespace {

namespace fs = std::filesystem;

constexpr const char* kScriptName = "plot_figure.py";
constexpr int kExitNoMatplotlib = 3;  // plot_figure.py's status when it cannot import matplotlib

// Text as valid UTF-8 with no control characters: an invalid byte becomes U+FFFD, a control
// character (tab, newline, ...) a space, as the old renderer drew them.
std::string clean_text(const std::string& s)
{
  std::string out;
  out.reserve(s.size());
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned c = p[i];
    if (c < 0x80) {
      out += (c < 0x20 || c == 0x7f) ? ' ' : static_cast<char>(c);
      ++i;
      continue;
    }
    // Length and smallest code point of a well-formed sequence starting with c.
    std::size_t len = 0;
    unsigned cp = 0, min = 0;
    if ((c & 0xE0) == 0xC0) len = 2, cp = c & 0x1F, min = 0x80;
    else if ((c & 0xF0) == 0xE0) len = 3, cp = c & 0x0F, min = 0x800;
    else if ((c & 0xF8) == 0xF0) len = 4, cp = c & 0x07, min = 0x10000;
    bool ok = len > 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) ok = false;
      else cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    ok = ok && cp >= min && cp <= 0x10FFFF && !(cp >= 0xD800 && cp <= 0xDFFF);
    if (ok) {
      out.append(s, i, len);
      i += len;
    } else {
      out += "\xEF\xBF\xBD";
      ++i;
    }
  }
  return out;
}

std::string number_array(const std::vector<double>& v)
{
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_number(v[i]);
  return s + "]";
}

std::string data_json(const Figure& fig, const std::string& png_path)
{
  const auto b = [](bool v) { return std::string(v ? "true" : "false"); };
  std::string j = "{\n";
  j += "  \"about\": " +
       json_quote(
           "data of " + clean_text(fs::path(png_path).filename().string()) +
           ", drawn by plot_figure.py (matplotlib); null is a NaN or infinite value, not drawn") +
       ",\n";
  j += "  \"title\": " + json_quote(clean_text(fig.title)) + ",\n";
  j += "  \"xlabel\": " + json_quote(clean_text(fig.xlabel)) + ",\n";
  j += "  \"ylabel\": " + json_quote(clean_text(fig.ylabel)) + ",\n";
  j += "  \"logx\": " + b(fig.logx) + ",\n";
  j += "  \"zero_line\": " + b(fig.zero_line) + ",\n";
  j += "  \"diagonal\": " + b(fig.diagonal) + ",\n";
  j += "  \"width\": " + std::to_string(fig.width) + ",\n";
  j += "  \"height\": " + std::to_string(fig.height) + ",\n";
  j += "  \"series\": [";
  for (std::size_t k = 0; k < fig.series.size(); ++k) {
    const Series& s = fig.series[k];
    char colour[8];
    std::snprintf(colour, sizeof colour, "#%06x", s.rgb & 0xFFFFFFu);
    j += k ? ",\n" : "\n";
    j += "    {\"label\": " + json_quote(clean_text(s.label)) + ", \"color\": \"" + colour +
         "\", \"line\": " + b(s.line) + ",\n";
    j += "     \"x\": " + number_array(s.x) + ",\n";
    j += "     \"y\": " + number_array(s.y) + ",\n";
    j += "     \"yerr\": " + number_array(s.yerr) + "}";
  }
  j += fig.series.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return j;
}

bool is_file(const std::string& p)
{
  struct stat st {};
  return !p.empty() && ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// plot_figure.py: $CAKEFLOW_PLOT_SCRIPT, else beside the executable, else in the source tree.
std::string find_script()
{
  if (const char* env = std::getenv("CAKEFLOW_PLOT_SCRIPT"); env && *env) {
    if (is_file(env)) return env;
    throw std::runtime_error(std::string("the drawing script $CAKEFLOW_PLOT_SCRIPT = ") + env +
                             " is not a file");
  }
  std::vector<std::string> tried;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) tried.push_back((exe.parent_path() / kScriptName).string());
  if (*CAKEFLOW_PLOT_SCRIPT_SOURCE) tried.push_back(CAKEFLOW_PLOT_SCRIPT_SOURCE);
  for (const std::string& p : tried)
    if (is_file(p)) return p;
  std::string list;
  for (const std::string& p : tried) list += (list.empty() ? "" : ", ") + p;
  throw std::runtime_error(std::string("the drawing script ") + kScriptName + " is not at " +
                           (list.empty() ? std::string("any known place") : list) +
                           " (set CAKEFLOW_PLOT_SCRIPT to its path)");
}

// The last lines of a child's output, trimmed, for an error message.
std::string tail_of(const std::string& out)
{
  std::size_t end = out.find_last_not_of(" \t\r\n");
  if (end == std::string::npos) return "";
  std::string t = out.substr(0, end + 1);
  if (t.size() > 1500) t = "..." + t.substr(t.size() - 1500);
  return t;
}

struct ChildResult {
  int spawn_errno = 0;  // posix_spawn failed (e.g. ENOENT: no such interpreter)
  int status = 0;       // waitpid status
  std::string output;   // stdout and stderr together
};

// Runs argv[0] (searched in PATH if it has no '/') with its stdout and stderr into a pipe; no shell.
ChildResult run_child(const std::vector<std::string>& args)
{
  ChildResult r;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    r.spawn_errno = errno;
    return r;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);  // dup2 clears FD_CLOEXEC on 1 and 2
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    r.spawn_errno = rc;
    return r;
  }
  char buf[4096];
  for (;;) {
    const ssize_t got = ::read(fds[0], buf, sizeof buf);
    if (got > 0) {
      r.output.append(buf, static_cast<std::size_t>(got));
      if (r.output.size() > 65536) r.output.erase(0, r.output.size() - 16384);
    } else if (got == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(fds[0]);
  while (::waitpid(pid, &r.status, 0) < 0 && errno == EINTR) {
  }
  return r;
}

void fsync_dir_of(const std::string& path)
{
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

// Draws data file `json` into the PNG `tmp` with plot_figure.py; throws std::runtime_error with
// the problem (not yet naming the figure) if no interpreter could do it.
void draw(const std::string& json, const std::string& tmp)
{
  const std::string script = find_script();
  ::unlink(tmp.c_str());  // a stale one from a crash must not pass for the new figure
  std::vector<std::string> pythons;
  const char* env = std::getenv("CAKEFLOW_PYTHON");
  const bool chosen = env && *env;
  if (chosen) pythons = {env};
  else pythons = {"/usr/bin/python3", "python3"};
  std::string problems;
  for (const std::string& py : pythons) {
    const ChildResult r = run_child({py, script, json, tmp});
    std::string problem;
    if (r.spawn_errno != 0) {
      problem = "cannot run " + py + ": " + std::strerror(r.spawn_errno);
    } else if (WIFEXITED(r.status) && WEXITSTATUS(r.status) == 0) {
      if (is_file(tmp)) return;
      problem = py + " " + script + " exited 0 but wrote no " + tmp;
    } else {
      const std::string how = WIFEXITED(r.status)
                                  ? "exited with status " + std::to_string(WEXITSTATUS(r.status))
                                  : "was killed by signal " + std::to_string(WTERMSIG(r.status));
      const std::string out = tail_of(r.output);
      problem = py + " " + script + " " + how + (out.empty() ? "" : ": " + out);
      // Only a missing matplotlib is worth another interpreter; any other failure is the answer.
      if (!(WIFEXITED(r.status) && WEXITSTATUS(r.status) == kExitNoMatplotlib)) {
        ::unlink(tmp.c_str());
        throw std::runtime_error(problem);
      }
    }
    ::unlink(tmp.c_str());
    problems += (problems.empty() ? "" : "; ") + problem;
  }
  throw std::runtime_error(problems +
                           (chosen ? "" : " (install python3-matplotlib, or set CAKEFLOW_PYTHON)"));
}

}  // namespace

std::string data_path(const std::string& png_path)
{
  const fs::path p(png_path);
  if (p.extension() == ".png") return fs::path(p).replace_extension(".json").string();
  return png_path + ".json";
}

void write_png(const Figure& fig, const std::string& path)
{
  if (fig.width < 64 || fig.width > 16384 || fig.height < 64 || fig.height > 16384)
    throw std::invalid_argument("plot: figure size " + std::to_string(fig.width) + "x" +
                                std::to_string(fig.height) + " outside [64, 16384]");
  const std::string title = clean_text(fig.title);
  const std::string name = "plot: " + path + (title.empty() ? "" : " (\"" + title + "\")") + ": ";
  const std::string json = data_path(path);
  try {
    io::write_text_atomic(json, data_json(fig, path));
  } catch (const std::exception& e) {
    throw std::runtime_error(name + "cannot write its data file: " + e.what());
  }
  const std::string tmp = path + ".tmp";
  try {
    draw(json, tmp);
  } catch (const std::exception& e) {
    throw std::runtime_error(name + e.what() + "; its data is in " + json);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(name + "cannot rename " + tmp + " to it: " + std::strerror(err) +
                             "; its data is in " + json);
  }
  fsync_dir_of(path);
}

}  // namespace cakeflow::plot
