#include "cli.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>

#include "peic/core/version.hpp"

namespace peic::cli {

namespace {

// The usage text first (the program's description; CLI11's generated usage line
// for a subcommand), then the options, the subcommands and the footer. An option
// shows its value as named by option_text (defaults and relations are in its
// description).
class Formatter : public CLI::Formatter {
 public:
  std::string make_option_opts(const CLI::Option* opt) const override {
    return opt->get_option_text().empty() ? std::string() : " " + opt->get_option_text();
  }
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode mode) const override {
    if (mode == CLI::AppFormatMode::Sub) return make_expanded(app);
    std::string out;
    if (app->get_parent() != nullptr) out += make_usage(app, name);
    out += make_description(app) + make_positionals(app) + make_groups(app, mode) + make_subcommands(app, mode);
    const std::string footer = make_footer(app);
    if (!footer.empty()) out += "\n" + footer;
    return out;
  }
};

bool to_number(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && *end == '\0';
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

CLI::Validator number_check(bool (*ok)(double, double, double), double lo, double hi, const std::string& what) {
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0;
        if (!to_number(s, v)) return "needs a number, got '" + s + "'";
        return ok(v, lo, hi) ? std::string() : "must be " + what + ", got '" + s + "'";
      },
      "");
}

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  if (!list.empty() && list.back() == ',') out.emplace_back();
  return out;
}

/// The parsed subcommand chain under app ("train" of "peic_gp train").
std::string program(const CLI::App& app) {
  std::string prog = app.get_name();
  for (const CLI::App* a = &app;;) {
    const auto subs = a->get_subcommands();
    if (subs.empty()) break;
    a = subs.front();
    prog += " " + a->get_name();
  }
  return prog;
}

const CLI::Option* find_option(const CLI::App& app, const std::string& name) {
  if (const CLI::Option* o = app.get_option_no_throw(name)) return o;
  for (const CLI::App* sub : app.get_subcommands())
    if (const CLI::Option* o = find_option(*sub, name)) return o;
  return nullptr;
}

std::string commands(const CLI::App& app) {
  std::string out;
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_group().empty()) continue;  // hidden
    out += (out.empty() ? "" : ", ") + sub->get_name();
  }
  return out;
}

/// CLI11's error text in the project's words where it has its own.
std::string message(const CLI::App& app, const CLI::ParseError& e) {
  const std::string what = e.what(), kind = e.get_name();
  const bool wants_command = app.get_require_subcommand_min() > 0 && app.get_subcommands().empty();
  for (const std::string& a : app.remaining(true))  // an unknown option first: it may explain the rest
    if (a.size() > 1 && a[0] == '-') return "unknown option " + a.substr(0, a.find('='));
  if (kind == "ExtrasError" || (kind == "RequiredError" && wants_command)) {
    // "The following argument(s) was/were not expected: a b"
    std::vector<std::string> args;
    if (kind == "ExtrasError") {
      std::stringstream ss(what.substr(what.find(": ") + 2));
      for (std::string a; ss >> a;) args.push_back(a);
    } else {
      args = app.remaining();
    }
    if (wants_command)
      return (args.empty() ? "missing command" : "unknown command '" + args.front() + "'") + " (" + commands(app) + ")";
    if (!args.empty()) return "unexpected argument '" + args.front() + "'";
  }
  if (kind == "ArgumentMismatch") {
    const std::string name = what.substr(0, what.find(':'));
    const std::string most = ": At Most 1 required but received ";
    if (const auto at = what.find(most); at != std::string::npos)
      return name + ": given " + what.substr(at + most.size()) + " times, takes one value";
    if (what.size() > 8 && what.compare(what.size() - 8, 8, " missing") == 0) return name + ": needs a value";
  }
  if (kind == "ConversionError" && what.rfind("Could not convert: ", 0) == 0) {
    const std::string rest = what.substr(19);
    const auto eq = rest.find(" = ");
    if (eq != std::string::npos) {
      const std::string name = rest.substr(0, eq), value = rest.substr(eq + 3);
      const CLI::Option* o = find_option(app, name);
      const bool integer = o && o->get_type_name().find("INT") != std::string::npos;
      return name + ": needs " + (integer ? "an integer" : "a number") + ", got '" + value + "'";
    }
  }
  return what;
}

}  // namespace

App::App(const std::string& name, const std::string& usage, const std::string& footer) : CLI::App(usage, name) {
  auto fmt = std::make_shared<Formatter>();
  fmt->label("Usage", "usage");
  fmt->label("Positionals", "Arguments");
  fmt->column_width(28);
  formatter(fmt);
  set_help_flag("-h,--help", "this text");
  set_version_flag("--version", version_line(name), "the program's name, peic's version and source revision");
  // every program's -q / -v (peic.progress gives the Python programs the same meaning)
  CLI::Option* q = add_flag("-q,--quiet", "errors only: no progress, event or summary lines on stderr");
  add_flag("-v,--verbose", "also the details on stderr (what is done, step by step)")->excludes(q);
  fallthrough();  // a subcommand's command line takes them too
  this->footer(footer);
}

std::string version_line(const std::string& program) {
  return program + " (peic " + peic::version() + ", source " + peic::source_revision() + ")";
}

namespace {
int g_verbosity = 1;
}

int verbosity() { return g_verbosity; }

void App::parse_or_exit(int argc, char** argv) {
  refuse_repeats(*this);
  try {
    parse(argc, argv);
    g_verbosity = get_option("--quiet")->count() > 0 ? 0 : get_option("--verbose")->count() > 0 ? 2 : 1;
  } catch (const CLI::CallForVersion& e) {  // --version
    std::cout << e.what() << "\n";
    std::exit(0);
  } catch (const CLI::Success&) {  // --help
    std::cout << help();
    std::exit(0);
  } catch (const CLI::ParseError& e) {
    fail(message(*this, e));
  }
}

void App::fail(const std::string& what) const {
  std::string line = what;
  for (char& c : line)
    if (c == '\n') c = ' ';
  std::fprintf(stderr, "%s: %s (see --help)\n", program(*this).c_str(), line.c_str());
  std::exit(2);
}

void refuse_repeats(CLI::App& app) {
  for (CLI::Option* o : app.get_options())
    if (o->get_type_size_max() >= 1 && o->get_expected_max() == 1) o->multi_option_policy(CLI::MultiOptionPolicy::Throw);
  for (CLI::App* sub : app.get_subcommands({})) refuse_repeats(*sub);
}

CLI::Validator positive() {
  return number_check([](double v, double, double) { return v > 0; }, 0, 0, "> 0");
}
CLI::Validator non_negative() {
  return number_check([](double v, double, double) { return v >= 0; }, 0, 0, ">= 0");
}
CLI::Validator in_range(double lo, double hi) {
  return number_check([](double v, double a, double b) { return v >= a && v <= b; }, lo, hi,
                      "in [" + format_number(lo) + ", " + format_number(hi) + "]");
}

CLI::Validator one_of(const std::vector<std::string>& words) {
  std::string list;
  for (std::size_t i = 0; i < words.size(); ++i)
    list += (i == 0 ? "" : i + 1 == words.size() ? " or " : ", ") + words[i];
  return CLI::Validator(
      [words, list](std::string& s) -> std::string {
        for (const auto& w : words)
          if (s == w) return {};
        return "must be " + list + ", got '" + s + "'";
      },
      "");
}

CLI::Validator number_list() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        for (const std::string& item : split(s)) {
          double v = 0;
          if (!to_number(item, v) || !std::isfinite(v)) return "'" + item + "' is not a number";
        }
        return {};
      },
      "");
}

CLI::Validator name_list() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        if (s.empty()) return "empty list";
        for (const std::string& item : split(s))
          if (item.empty()) return "empty name in list '" + s + "'";
        return {};
      },
      "");
}

std::vector<double> split_numbers(const std::string& list) {
  std::vector<double> out;
  for (const std::string& item : split(list)) out.push_back(std::strtod(item.c_str(), nullptr));
  return out;
}

std::vector<std::string> split_names(const std::string& list) { return split(list); }

std::string absolute(const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  char buf[PATH_MAX];
  if (!getcwd(buf, sizeof(buf))) return path;
  return std::string(buf) + "/" + path;
}

std::string data_root(const std::string& repo) {
  if (!repo.empty()) return repo;
  struct stat st;
  const std::string src = PEIC_DEFAULT_DATA_DIR;
  if (stat((src + "/models").c_str(), &st) == 0) return src;
  return PEIC_INSTALLED_DATA_DIR;
}

}  // namespace peic::cli
