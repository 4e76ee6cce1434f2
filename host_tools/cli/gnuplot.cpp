#include "gnuplot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>
#include <vector>

#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/files.hpp"

extern char** environ;

namespace mqrbf::cli {

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// gnuplot's message for the first error is its last non-empty stderr line
// ("script.gp" line 7: undefined variable: x); the lines above echo the script.
std::string last_line(const std::string& text) {
  std::string last;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.find_first_not_of(" \t\r^") != std::string::npos) last = line;
  }
  return last;
}

std::string terminal_line(const ImageTarget& target) {
  const std::string size = std::to_string(target.size.width) + "," + std::to_string(target.size.height);
  // noenhanced: names and units print as written (no ^ superscripts, no _ subscripts).
  // fixed: the SVG states its width and height, the size asked for.
  if (target.format == ImageFormat::svg) {
    return "set terminal svg size " + size + " fixed noenhanced font 'DejaVu Sans,11' background rgb 'white'\n";
  }
  return "set terminal pngcairo size " + size + " noenhanced font 'DejaVu Sans,10' background rgb 'white'\n";
}

// Runs program with one argument, stdin from /dev/null, stdout and stderr into log.
// Returns the exit status, or −errno when it could not be started.
int run_program(const std::string& program, const std::string& argument, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char> program_arg(program.begin(), program.end());
  program_arg.push_back('\0');
  std::vector<char> script_arg(argument.begin(), argument.end());
  script_arg.push_back('\0');
  char* argv[] = {program_arg.data(), script_arg.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -spawned;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -errno;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

planner::Result<ImageFormat> image_format_of(const fs::path& path, std::string_view flag) {
  const std::string extension = path.extension().string();
  if (extension == ".png") return ImageFormat::png;
  if (extension == ".svg") return ImageFormat::svg;
  return planner::Error{std::string(flag) + ": '" + path.string() + "': expected a .png or .svg file name"};
}

planner::Result<ImageSize> parse_image_size(std::string_view text, std::string_view flag) {
  const planner::Error error{std::string(flag) + ": expected WIDTH,HEIGHT in pixels (100 … 10000), got '" +
                             std::string(text) + "'"};
  const std::size_t separator = text.find_first_of(",x");
  if (separator == std::string_view::npos) return error;
  ImageSize size;
  const auto parse = [](std::string_view part, int& value) {
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
    return ec == std::errc{} && end == part.data() + part.size() && value >= 100 && value <= 10000;
  };
  if (!parse(text.substr(0, separator), size.width) || !parse(text.substr(separator + 1), size.height)) return error;
  return size;
}

Gnuplot::Gnuplot() {
  std::error_code error;
  const fs::path base = fs::temp_directory_path(error);
  std::string pattern = ((error ? fs::path("/tmp") : base) / "mqrbf-plot-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    setup_error_ = "cannot create a temporary directory for gnuplot (" + std::generic_category().message(errno) + ")";
    return;
  }
  directory_ = pattern;
}

Gnuplot::~Gnuplot() {
  if (directory_) {
    std::error_code ignored;
    fs::remove_all(*directory_, ignored);
  }
}

planner::Result<std::string> Gnuplot::write_data(const std::string& name, std::string_view contents) {
  if (!directory_) return planner::Error{setup_error_};
  const fs::path path = *directory_ / name;
  std::ofstream out(path, std::ios::binary);
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  out.flush();
  if (!out) return planner::Error{path.string() + ": cannot write gnuplot data"};
  return planner::escape::gnuplot_string(path.string());
}

namespace {

// The figure to its path, or to stdout for "" and "-" (plot without -o).
planner::Result<bool> deliver(const fs::path& path, const std::string& image) {
  if (path.empty() || path == "-") {
    std::cout.write(image.data(), static_cast<std::streamsize>(image.size()));
    std::cout.flush();
    if (!std::cout) return planner::Error{"stdout: cannot write the figure"};
    return true;
  }
  return planner::write_file_atomically(path, image);
}

}  // namespace

planner::Result<bool> Gnuplot::render(std::string_view script, const ImageTarget& target) {
  if (!directory_) return planner::Error{setup_error_};
  // gnuplot draws into the private directory; the figure then goes to the user's path
  // through the one output writer (symlinks, devices, no temporary left behind).
  const fs::path temporary = *directory_ / "figure.out";
  std::string text = terminal_line(target);
  text += "set encoding utf8\nset output " + planner::escape::gnuplot_string(temporary.string()) + "\n";
  text += script;
  text += "\nunset output\n";
  const planner::Result<std::string> script_file = write_data("figure.gp", text);
  if (!script_file) return script_file.error();

  const char* configured = std::getenv("MQRBF_GNUPLOT");
  const std::string program = configured != nullptr && *configured != '\0' ? configured : "gnuplot";
  const fs::path log = *directory_ / "gnuplot.log";
  const int status = run_program(program, (*directory_ / "figure.gp").string(), log);
  std::error_code ignored;
  if (status < 0) fs::remove(temporary, ignored);
  if (status == -ENOENT) {
    return planner::Error{program + ": not found; plots need gnuplot (Debian package gnuplot-nox, see scripts/setup.sh)"};
  }
  if (status < 0) {
    return planner::Error{program + ": cannot run (" + std::generic_category().message(-status) + ")"};
  }
  if (status != 0 || !fs::exists(temporary) || fs::file_size(temporary, ignored) == 0) {
    fs::remove(temporary, ignored);
    const std::string message = last_line(read_text(log));
    return planner::Error{program + ": failed (exit status " + std::to_string(status) + ")" +
                          (message.empty() ? std::string() : ": " + message)};
  }
  if (target.format == ImageFormat::svg && !target.title.empty()) {
    // gnuplot titles every SVG "Gnuplot" (its `name` option takes only an identifier).
    std::string svg = read_text(temporary);
    const std::string placeholder = "<title>Gnuplot</title>";
    if (const std::size_t at = svg.find(placeholder); at != std::string::npos) {
      svg.replace(at, placeholder.size(),
                  "<title>" + planner::escape::xml_text(planner::escape::visible(target.title)) + "</title>");
      return deliver(target.path, svg);
    }
  }
  return deliver(target.path, read_text(temporary));
}

}  // namespace mqrbf::cli
