#pragma once
// Helpers for tests that start real navrl processes and read what they leave behind:
// temporary directories, log files, metrics CSVs, polling with a deadline.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "util/subprocess.h"

namespace navrl::testing_support {

// A fresh directory under the test temp dir, unique per process.
inline std::string tmp_dir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path d =
      fs::path(::testing::TempDir()) / ("navrl_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Occurrences of `needle` in the file at `path`.
inline int count_in_file(const std::string& path, const std::string& needle) {
  const std::string s = slurp(path);
  int n = 0;
  for (std::size_t at = s.find(needle); at != std::string::npos; at = s.find(needle, at + 1)) ++n;
  return n;
}

// A child process with its stdout and stderr in `log`.
inline std::unique_ptr<ChildProcess> start_logged(const std::vector<std::string>& argv,
                                                  const std::string& log) {
  SpawnOptions o;
  o.log_file = log;
  return std::make_unique<ChildProcess>(argv, o);
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string get(std::size_t row, const std::string& col) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == col) return i < rows[row].size() ? rows[row][i] : "";
    }
    ADD_FAILURE() << "no column " << col;
    return "";
  }
  // The last row's value of `col`, or "" without rows.
  std::string last(const std::string& col) const {
    return rows.empty() ? "" : get(rows.size() - 1, col);
  }
};

inline Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    // RFC 4180 cells: a quoted cell may hold commas (no quotes or newlines inside here).
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (const char ch : line) {
      if (ch == '"') {
        quoted = !quoted;
      } else if (ch == ',' && !quoted) {
        cells.emplace_back();
      } else {
        cells.back() += ch;
      }
    }
    if (first)
      c.header = cells;
    else
      c.rows.push_back(cells);
    first = false;
  }
  return c;
}

// Waits until `pred` holds, polling; false after `timeout`.
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return pred();
}

// Prints the named logs when the test has failed by the end of the scope (an ASSERT
// returns early, and the learner's log is what explains most failures).
struct LogsOnFailure {
  std::vector<std::string> paths;
  ~LogsOnFailure() {
    if (!::testing::Test::HasFailure()) return;
    for (const std::string& p : paths) {
      std::cerr << "===== " << p << " =====\n" << slurp(p) << "\n";
    }
  }
};

}  // namespace navrl::testing_support
