// The programs' command lines (CLI11) with the project's conventions: -h/--help
// prints the usage text, the options and the exit statuses on stdout (exit 0);
// --version one line: the program, peic's version and source revision (exit 0);
// a usage error is one line `PROG: what (see --help)` on stderr (exit 2); an
// option that takes one value may be given once.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace peic::cli {

/// A CLI::App whose help starts with `usage` (the usage line and what the program does), lists
/// the options and ends with `footer` (the exit statuses). Subcommands inherit its conventions.
/// It has -q/--quiet and -v/--verbose (verbosity()).
class App : public CLI::App {
 public:
  App(const std::string& name, const std::string& usage, const std::string& footer = "");

  /// Parses argv. --help: the help on stdout, exit 0; a usage error: one line on stderr, exit 2.
  void parse_or_exit(int argc, char** argv);

  /// A usage error found after parsing: `PROG: what (see --help)` on stderr, exit 2.
  [[noreturn]] void fail(const std::string& what) const;
};

/// "PROGRAM (peic VERSION, source REVISION)", what --version prints.
std::string version_line(const std::string& program);

/// Every program's verbosity, from its -q / -v (App::parse_or_exit): 0 errors only (-q), 1 the
/// progress, event and summary lines (default), 2 also the details (-v). What a program writes to
/// stdout or to files it was asked for does not depend on it.
int verbosity();

/// Sets MultiOptionPolicy::Throw on every option of app (and its subcommands) that takes one
/// value: given twice, it is a usage error. parse_or_exit calls it.
void refuse_repeats(CLI::App& app);

/// Number checks of an option's value, with the message `--name: must be ..., got 'v'`;
/// NaN never passes.
CLI::Validator positive();
CLI::Validator non_negative();
CLI::Validator in_range(double lo, double hi);
/// The value is one of `words`.
CLI::Validator one_of(const std::vector<std::string>& words);
/// A comma-separated list of finite numbers / of non-empty names.
CLI::Validator number_list();
CLI::Validator name_list();

/// Splits a comma-separated list (checked by number_list / name_list).
std::vector<double> split_numbers(const std::string& list);
std::vector<std::string> split_names(const std::string& list);

/// A path given on the command line, made absolute against the working directory.
std::string absolute(const std::string& path);

/// The repository/data root: repo (--repo) if given, else the build's source tree if it exists,
/// else the install's data dir.
std::string data_root(const std::string& repo);

}  // namespace peic::cli
